//! `neurosym-train plot-ros2`: what a ROS 2 robot received from the server, drawn as RViz would
//! show it: the last `MarkerArray`'s line strips (opacity as published: the path's confidence
//! relative to the person's most likely one), and each person's track so far (the initial poses of
//! the `PredictedObjects` received before). Input: the JSON lines `tests/ros2/rmw_node.py run`
//! prints (`scripts/ros2-picture.sh` makes them from a replayed ZARA1 test sequence).

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use neurosym_core::track::Point;
use plotters::prelude::*;
use serde_json::Value;

use crate::plot_panel::fit_aspect;
use crate::plot_text::{FAMILY, TITLE_LINE, draw_title, register, tick};

/// Flags of `plot-ros2`.
#[derive(Debug, Args)]
pub struct PlotRos2Args {
    /// The received samples, one JSON object per line (`rmw_node.py run` output).
    #[arg(long)]
    pub input: PathBuf,
    /// The PNG to write.
    #[arg(long)]
    pub out: PathBuf,
    /// A title line under the first (what was replayed).
    #[arg(long, default_value = "")]
    pub caption: String,
    /// Image size, pixels.
    #[arg(long, default_value_t = 900)]
    pub width: u32,
    /// Image height, pixels.
    #[arg(long, default_value_t = 700)]
    pub height: u32,
}

/// A line strip: its points and opacity.
struct Strip {
    points: Vec<Point>,
    alpha: f64,
}

/// Per object (its UUID in hex), its positions over the messages.
type Tracks = BTreeMap<String, Vec<Point>>;

fn xy(p: &Value) -> Point {
    [
        p["x"].as_f64().unwrap_or(0.0),
        p["y"].as_f64().unwrap_or(0.0),
    ]
}

/// The last MarkerArray's strips and, per object, its initial positions over the messages.
fn read(args: &PlotRos2Args) -> Result<(Vec<Strip>, Tracks)> {
    let text = std::fs::read_to_string(&args.input)
        .with_context(|| format!("reading {}", args.input.display()))?;
    let mut strips = Vec::new();
    let mut tracks = Tracks::new();
    let mut last = std::collections::BTreeSet::new();
    for line in text.lines().filter(|l| l.starts_with('{')) {
        let sample: Value = serde_json::from_str(line)?;
        let msg = &sample["msg"];
        match sample["type"].as_str() {
            Some("MarkerArray") => {
                strips = msg["markers"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .map(|m| Strip {
                        points: m["points"]
                            .as_array()
                            .into_iter()
                            .flatten()
                            .map(xy)
                            .collect(),
                        alpha: m["color"]["a"].as_f64().unwrap_or(1.0),
                    })
                    .collect();
            }
            Some("PredictedObjects") => {
                last = msg["objects"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|o| o["object_id"]["uuid"].as_str().map(str::to_string))
                    .collect();
                for o in msg["objects"].as_array().into_iter().flatten() {
                    let id = o["object_id"]["uuid"].as_str().unwrap_or("").to_string();
                    let p = &o["kinematics"]["initial_pose_with_covariance"]["pose"]["position"];
                    tracks.entry(id).or_default().push(xy(p));
                }
            }
            _ => {}
        }
    }
    if strips.is_empty() {
        bail!("{}: no MarkerArray with markers", args.input.display());
    }
    // The people of the last message (those who left have no paths any more).
    tracks.retain(|id, _| last.contains(id));
    Ok((strips, tracks))
}

/// Draws the picture.
pub fn run(args: &PlotRos2Args) -> Result<()> {
    register()?;
    let (strips, tracks) = read(args)?;
    let points: Vec<Point> = strips
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .collect();
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for p in points.iter().chain(tracks.values().flatten()) {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k] - 0.5);
            hi[k] = hi[k].max(p[k] + 0.5);
        }
    }
    let root = BitMapBackend::new(&args.out, (args.width, args.height)).into_drawing_area();
    root.fill(&WHITE)?;
    let title = vec![
        format!(
            "MarkerArray received over rmw_zenoh: {} paths of {} people",
            strips.len(),
            tracks.len()
        ),
        args.caption.clone(),
        "blue: the paths (opacity: confidence over the person's best); black: each person's \
         track so far (the messages' initial poses), the dot now"
            .to_string(),
    ];
    let (title_area, chart_area) = root.split_vertically(title.len() as u32 * TITLE_LINE + 8);
    draw_title(&title_area, &title)?;
    let (w, h) = chart_area.dim_in_pixel();
    let (lo, hi) = fit_aspect(
        (lo, hi),
        (w.saturating_sub(60).max(1), h.saturating_sub(40).max(1)),
    );
    let mut chart = ChartBuilder::on(&chart_area)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .margin_right(8)
        .build_cartesian_2d(lo[0]..hi[0], lo[1]..hi[1])?;
    chart
        .configure_mesh()
        .x_desc("x (m, the message's frame)")
        .y_desc("y (m)")
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style((FAMILY, 11))
        .axis_desc_style((FAMILY, 12))
        .bold_line_style(RGBColor(210, 210, 210))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()?;
    let blue = RGBColor(31, 143, 255);
    for strip in &strips {
        let line = strip.points.iter().map(|p| (p[0], p[1]));
        chart.draw_series(LineSeries::new(line, blue.mix(strip.alpha).stroke_width(2)))?;
    }
    for track in tracks.values() {
        chart.draw_series(LineSeries::new(
            track.iter().map(|p| (p[0], p[1])),
            BLACK.stroke_width(3),
        ))?;
        if let Some(last) = track.last() {
            chart.draw_series(std::iter::once(Circle::new(
                (last[0], last[1]),
                4,
                BLACK.filled(),
            )))?;
        }
    }
    root.present()
        .with_context(|| format!("writing {}", args.out.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_the_last_marker_array_and_refuses_input_without_one() -> Result<()> {
        let dir = tempfile::tempdir()?;
        let input = dir.path().join("received.jsonl");
        let person = r#"{"object_id": {"uuid": "aa"}, "kinematics": {"initial_pose_with_covariance": {"pose": {"position": {"x": 1.0, "y": 2.0}}}}}"#;
        let strip =
            r#"{"points": [{"x": 1.0, "y": 2.0}, {"x": 2.0, "y": 2.5}], "color": {"a": 0.5}}"#;
        let lines = [
            format!(r#"{{"type": "PredictedObjects", "msg": {{"objects": [{person}]}}}}"#),
            format!(r#"{{"type": "MarkerArray", "msg": {{"markers": [{strip}]}}}}"#),
        ];
        std::fs::write(&input, lines.join("\n"))?;
        let args = PlotRos2Args {
            input: input.clone(),
            out: dir.path().join("m.png"),
            caption: String::new(),
            width: 320,
            height: 240,
        };
        run(&args)?;
        let png = std::fs::read(&args.out)?;
        assert_eq!(&png[1..4], b"PNG");
        std::fs::write(&input, &lines[0])?;
        assert!(run(&args).is_err(), "no MarkerArray");
        Ok(())
    }
}
