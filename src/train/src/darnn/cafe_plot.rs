//! `neurosym-train plot-cafe`: a PNG of a few café test windows, one row each, one column per
//! DA-RNN model file. In every panel: the cluster's other members over the observed frames in grey
//! (static objects as grey squares), the centre's observed track in black (a dot at its last
//! position), the ground truth in green, constant velocity in orange and the model's forecast in
//! blue, on a 1 m grid with a 1 m scale bar in the lower left corner. The panels of a row share one
//! square viewport around the centre's tracks and forecasts.
//!
//! The windows are those of the first model's configuration, the test split at `--pred-len`, in
//! which the centre's ground truth moves at least 1 m, spread evenly over the split. No text in the
//! image (as `plot`); the docs caption it.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, ensure};
use clap::Args;
use neurosym_core::cluster::{ClusterConfig, ClusterWindow};
use neurosym_core::dataset::data_root;
use neurosym_core::track::Point;
use neurosym_nets::darnn::DarnnPredictor;
use neurosym_nets::model_file::read_model_file;
use neurosym_nets::predictor::Predictor;
use plotters::prelude::*;

use super::{cv_predictions, load_cafe};

/// Arguments of `neurosym-train plot-cafe`.
#[derive(Debug, Clone, Args)]
pub struct CafePlotArgs {
    /// DA-RNN model files, comma-separated: one column each.
    #[arg(long, value_delimiter = ',', required = true)]
    pub models: Vec<PathBuf>,
    /// Predicted steps (≤ every model's horizon).
    #[arg(long, default_value_t = 8)]
    pub pred_len: usize,
    /// Windows to draw (rows).
    #[arg(long, default_value_t = 3)]
    pub windows: usize,
    /// Panel size in pixels.
    #[arg(long, default_value_t = 420)]
    pub panel: u32,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
    /// Data root (holds jrdb/); defaults to $NEUROSYM_DATA or the checkout's data/.
    #[arg(long, env = "NEUROSYM_DATA")]
    pub data_root: Option<PathBuf>,
}

const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);
const GREEN: RGBColor = RGBColor(44, 160, 44);
const GREY: RGBColor = RGBColor(170, 170, 170);

fn load(path: &Path) -> Result<DarnnPredictor> {
    let file = read_model_file(path).with_context(|| format!("loading {}", path.display()))?;
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("model");
    Ok(DarnnPredictor::from_manifest(
        name,
        &file.manifest,
        file.tensors,
    )?)
}

/// `count` windows whose centre moves ≥ 1 m over its ground truth, spread evenly.
fn pick(windows: &[ClusterWindow], h: usize, count: usize) -> Vec<usize> {
    let moving: Vec<usize> = (0..windows.len())
        .filter(|&i| {
            let w = &windows[i];
            let last = w.observed[w.observed.len() - 1];
            let end = [w.target[2 * h - 2] as f64, w.target[2 * h - 1] as f64];
            (end[0] - last[0]).hypot(end[1] - last[1]) >= 1.0
        })
        .collect();
    let n = count.min(moving.len());
    (0..n)
        .map(|k| moving[(2 * k + 1) * moving.len() / (2 * n)])
        .collect()
}

/// Runs `neurosym-train plot-cafe`.
pub fn run(args: &CafePlotArgs) -> Result<()> {
    ensure!(
        args.windows > 0 && args.pred_len > 0,
        "--windows and --pred-len must be > 0"
    );
    let models = args
        .models
        .iter()
        .map(|p| load(p))
        .collect::<Result<Vec<_>>>()?;
    let cfg = models[0].net().config().clone();
    let qtc = models[0].spec().qtc.unwrap_or_default();
    let root = data_root(args.data_root.as_deref());
    let cluster = ClusterConfig {
        radius: cfg.radius,
        n_star: cfg.n_star,
    };
    let data = load_cafe(&root, cluster, &qtc, cfg.obs_len, args.pred_len)?;
    let test = &data.splits.test;
    let picked = pick(test, args.pred_len, args.windows);
    ensure!(!picked.is_empty(), "no test window whose centre moves 1 m");
    let h = args.pred_len;
    let (cols, rows) = (models.len(), picked.len());
    let area = BitMapBackend::new(
        &args.out,
        (cols as u32 * args.panel, rows as u32 * args.panel),
    )
    .into_drawing_area();
    area.fill(&WHITE)?;
    let panels = area.split_evenly((rows, cols));
    for (r, &i) in picked.iter().enumerate() {
        let w = &test[i];
        let cv = cv_predictions(&[w], h);
        let preds = models
            .iter()
            .map(|m| m.predict_windows(&[w], h))
            .collect::<neurosym_nets::Result<Vec<_>>>()?;
        let view = viewport(w, preds.iter().chain([&cv]));
        for (c, pred) in preds.iter().enumerate() {
            draw_panel(&panels[r * cols + c], w, &cv, pred, view)?;
        }
    }
    area.present()?;
    eprintln!("wrote {} (test windows {picked:?})", args.out.display());
    Ok(())
}

/// Points of a (H, 2) f32 trajectory.
fn points(v: &[f32]) -> impl Iterator<Item = (f64, f64)> + '_ {
    v.chunks(2).map(|p| (p[0] as f64, p[1] as f64))
}

/// A square viewport (lower corner, side) around the centre's observed track, its target and the
/// forecasts, at least 3 m wide.
fn viewport<'a>(w: &ClusterWindow, preds: impl Iterator<Item = &'a Vec<f32>>) -> (Point, f64) {
    let all: Vec<(f64, f64)> = w
        .observed
        .iter()
        .map(|p| (p[0], p[1]))
        .chain(points(&w.target))
        .chain(preds.flat_map(|p| points(p).collect::<Vec<_>>()))
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (x, y) in all {
        lo = [lo[0].min(x), lo[1].min(y)];
        hi = [hi[0].max(x), hi[1].max(y)];
    }
    let side = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(3.0) * 1.2;
    let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    ([c[0] - side / 2.0, c[1] - side / 2.0], side)
}

/// The other members' observed positions, one track each (absent frames left out).
fn members(w: &ClusterWindow) -> Vec<Vec<(f64, f64)>> {
    let (n, t) = (w.mask.len() / 2, w.observed.len());
    (1..n)
        .filter(|&m| w.mask[m] > 0.0)
        .map(|m| {
            (0..t)
                .map(|i| (w.x[m * t + i] as f64, w.x[(n + m) * t + i] as f64))
                .filter(|p| *p != (0.0, 0.0))
                .collect()
        })
        .collect()
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    w: &ClusterWindow,
    cv: &[f32],
    pred: &[f32],
    (lo, side): (Point, f64),
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let inner = area.margin(6, 6, 6, 6);
    inner.fill(&RGBColor(250, 250, 250))?;
    let (hi_x, hi_y) = (lo[0] + side, lo[1] + side);
    let mut chart = ChartBuilder::on(&inner).build_cartesian_2d(lo[0]..hi_x, lo[1]..hi_y)?;
    let grid = RGBColor(225, 225, 225);
    for x in lo[0].ceil() as i64..=hi_x.floor() as i64 {
        let x = x as f64;
        chart.draw_series(LineSeries::new(
            [(x, lo[1]), (x, hi_y)],
            grid.stroke_width(1),
        ))?;
    }
    for y in lo[1].ceil() as i64..=hi_y.floor() as i64 {
        let y = y as f64;
        chart.draw_series(LineSeries::new(
            [(lo[0], y), (hi_x, y)],
            grid.stroke_width(1),
        ))?;
    }
    for track in members(w) {
        let still = track.windows(2).all(|p| p[0] == p[1]);
        if still && !track.is_empty() {
            chart.draw_series(std::iter::once(Rectangle::new(
                [
                    (track[0].0 - 0.1, track[0].1 - 0.1),
                    (track[0].0 + 0.1, track[0].1 + 0.1),
                ],
                GREY.filled(),
            )))?;
        } else {
            chart.draw_series(LineSeries::new(track, GREY.stroke_width(2)))?;
        }
    }
    let last = w.observed[w.observed.len() - 1];
    let from_last = |v: &[f32]| -> Vec<(f64, f64)> {
        std::iter::once((last[0], last[1]))
            .chain(points(v))
            .collect()
    };
    chart.draw_series(LineSeries::new(from_last(&w.target), GREEN.stroke_width(3)))?;
    chart.draw_series(LineSeries::new(from_last(cv), ORANGE.stroke_width(2)))?;
    chart.draw_series(LineSeries::new(from_last(pred), BLUE.stroke_width(2)))?;
    let obs = w.observed.iter().map(|p| (p[0], p[1]));
    chart.draw_series(LineSeries::new(obs, BLACK.stroke_width(3)))?;
    chart.draw_series(std::iter::once(Circle::new(
        (last[0], last[1]),
        4,
        BLACK.filled(),
    )))?;
    let (bx, by) = (lo[0] + 0.05 * side, lo[1] + 0.05 * side);
    chart.draw_series(LineSeries::new(
        [(bx, by), (bx + 1.0, by)],
        BLACK.stroke_width(4),
    ))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A window (n* = 2, T = 2, H = 1) whose centre ends `moved` m from its last observed position.
    fn window(moved: f32) -> ClusterWindow {
        ClusterWindow {
            centre_id: 1,
            start: 0,
            // member 1 present at frame 0 only: (5, 6), then absent (0, 0)
            x: vec![0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 6.0, 0.0],
            alpha: vec![1.0; 8],
            mask: vec![1.0; 4],
            y_hist: vec![0.0, 0.0],
            target: vec![moved, 0.0],
            observed: vec![[0.0, 0.0], [0.0, 0.0]],
        }
    }

    #[test]
    fn picks_moving_windows_evenly_and_leaves_absent_frames_out() {
        let w: Vec<ClusterWindow> = [0.5, 1.0, 2.0, 0.1, 3.0].map(window).to_vec();
        assert_eq!(pick(&w, 1, 3), vec![1, 2, 4]);
        assert_eq!(pick(&w, 1, 1), vec![2]);
        assert!(pick(&w[..1], 1, 2).is_empty());
        assert_eq!(members(&w[0]), vec![vec![(5.0, 6.0)]]);
    }
}
