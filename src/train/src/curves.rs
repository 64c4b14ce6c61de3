//! `neurosym-train curves`: a PNG of validation ADE (left) and FDE (right) against training
//! iterations for one or more runs, read from the validation history in each model file's
//! manifest ([`crate::val_history`]). One colour per run, named by the file stem; a title, a
//! legend and axes with units in each panel; the text in the font the binary ships.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, ensure};
use clap::Args;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::model_name;
use crate::plot_panel::emptiest_corner;
use crate::plot_text::{self, FAMILY, TITLE_LINE, draw_title, tick};
use crate::val_history::{CurveMetric, ValPoint, read_history};

/// Arguments of `neurosym-train curves`.
#[derive(Debug, Clone, Args)]
pub struct CurvesArgs {
    /// Model files, comma-separated: one curve each (at most 10).
    #[arg(long, value_delimiter = ',', required = true)]
    pub runs: Vec<PathBuf>,
    /// Which validation numbers: best of K (scene protocol; `--keep best-val` runs) or one sample.
    #[arg(long, value_enum, default_value_t = CurveMetric::BestOfK)]
    pub metric: CurveMetric,
    /// Image width in pixels (two panels side by side).
    #[arg(long, default_value_t = 1200)]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 480)]
    pub height: u32,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
}

/// One colour per run (matplotlib's tab10).
const RUN_COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// A run's curve: its name and history.
#[derive(Debug, Clone)]
pub struct Curve {
    /// The model file's stem.
    pub name: String,
    /// Its validations, in order.
    pub points: Vec<ValPoint>,
}

/// Which of a point's numbers a panel shows.
#[derive(Debug, Clone, Copy)]
enum Axis {
    Ade,
    Fde,
}

impl Axis {
    fn value(self, p: &ValPoint) -> f64 {
        match self {
            Axis::Ade => p.ade,
            Axis::Fde => p.fde,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Axis::Ade => "ADE",
            Axis::Fde => "FDE",
        }
    }
}

/// Runs `neurosym-train curves`.
pub fn run(args: &CurvesArgs) -> Result<()> {
    ensure!(
        !args.runs.is_empty() && args.runs.len() <= RUN_COLOURS.len(),
        "--runs takes 1 to {} model files",
        RUN_COLOURS.len()
    );
    ensure!(
        args.width >= 400 && args.height >= 200,
        "--width must be at least 400 and --height at least 200 pixels"
    );
    let curves = args
        .runs
        .iter()
        .map(|path| load_curve(path, args.metric))
        .collect::<Result<Vec<_>>>()?;
    plot_text::register()?;
    draw_curves(&curves, args.metric, (args.width, args.height), &args.out)?;
    eprintln!("wrote {} (runs: {})", args.out.display(), curves.len());
    Ok(())
}

/// The curve of the model file at `path`.
pub fn load_curve(path: &Path, metric: CurveMetric) -> Result<Curve> {
    let points = read_history(path, metric)
        .with_context(|| format!("reading the validation history of {}", path.display()))?;
    Ok(Curve {
        name: model_name(&path.to_string_lossy()),
        points,
    })
}

/// Draws `curves` into the PNG `out` of `size` pixels.
pub fn draw_curves(
    curves: &[Curve],
    metric: CurveMetric,
    size: (u32, u32),
    out: &Path,
) -> Result<()> {
    let root = BitMapBackend::new(out, size).into_drawing_area();
    draw_into(&root, curves, metric)?;
    root.present()
        .with_context(|| format!("writing {}", out.display()))?;
    Ok(())
}

/// Draws `curves` into `root`: a title over an ADE and an FDE panel.
fn draw_into<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    curves: &[Curve],
    metric: CurveMetric,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (title, body) = root.split_vertically(TITLE_LINE + 10);
    let which = match metric {
        CurveMetric::BestOfK => "best of K, scene protocol",
        CurveMetric::OneSample => "one sample",
    };
    draw_title(
        &title,
        &[format!("Validation ADE and FDE during training ({which})")],
    )?;
    let halves = body.split_evenly((1, 2));
    draw_axis(&halves[0], curves, Axis::Ade)?;
    draw_axis(&halves[1], curves, Axis::Fde)?;
    Ok(())
}

/// One panel: `axis` of every curve against iterations.
fn draw_axis<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    curves: &[Curve],
    axis: Axis,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (x_max, (y_lo, y_hi)) = ranges(curves, axis);
    let mut chart = ChartBuilder::on(area)
        .caption(format!("val {}", axis.name()), (FAMILY, 14))
        .margin(10)
        .margin_right(24)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..x_max, y_lo..y_hi)?;
    chart
        .configure_mesh()
        .x_desc("iterations")
        .y_desc(format!("val {} (m)", axis.name()))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&tick)
        .max_light_lines(1)
        .label_style((FAMILY, 11))
        .axis_desc_style((FAMILY, 12))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(242, 242, 242))
        .draw()?;
    for (c, colour) in curves.iter().zip(RUN_COLOURS.iter().cycle()) {
        let line = c.points.iter().map(|p| (p.iteration as f64, axis.value(p)));
        let colour = *colour;
        chart
            .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))?
            .label(c.name.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour.stroke_width(2)));
        chart.draw_series(line.map(|xy| Circle::new(xy, 2, colour.filled())))?;
    }
    chart
        .configure_series_labels()
        .position(emptiest_corner(
            &points(curves, axis),
            ([0.0, y_lo], [x_max, y_hi]),
        ))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .label_font((FAMILY, 11))
        .draw()?;
    Ok(())
}

/// Every (iteration, value) point of `axis` in `curves`.
fn points(curves: &[Curve], axis: Axis) -> Vec<[f64; 2]> {
    curves
        .iter()
        .flat_map(|c| &c.points)
        .map(|p| [p.iteration as f64, axis.value(p)])
        .collect()
}

/// Free space above the highest value, as a share of the values' span: room for the legend
/// above curves that fall.
const HEADROOM: f64 = 0.35;

/// The x range's end (the last iteration) and the y range (every value, 5% of the span below,
/// [`HEADROOM`] above) of `axis` over `curves`.
fn ranges(curves: &[Curve], axis: Axis) -> (f64, (f64, f64)) {
    let points = curves.iter().flat_map(|c| &c.points);
    let x_max = points
        .clone()
        .map(|p| p.iteration)
        .max()
        .unwrap_or(1)
        .max(1) as f64;
    let (lo, hi) = points
        .map(|p| axis.value(p))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    let span = (hi - lo).max(0.01);
    (x_max, (lo - 0.05 * span, hi + HEADROOM * span))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(name: &str, points: &[(u64, f64, f64)]) -> Curve {
        Curve {
            name: name.into(),
            points: points
                .iter()
                .map(|&(iteration, ade, fde)| ValPoint {
                    iteration,
                    ade,
                    fde,
                })
                .collect(),
        }
    }

    #[test]
    fn ranges_cover_every_run_with_a_margin() {
        let a = curve("a", &[(100, 0.5, 1.0), (200, 0.4, 0.9)]);
        let b = curve("b", &[(100, 0.6, 1.2), (300, 0.45, 0.8)]);
        let (x, (lo, hi)) = ranges(&[a.clone(), b.clone()], Axis::Ade);
        assert_eq!(x, 300.0);
        assert!(
            (lo - 0.39).abs() < 1e-12 && (hi - 0.67).abs() < 1e-12,
            "{lo} {hi}"
        );
        let (_, (lo, hi)) = ranges(&[a, b], Axis::Fde);
        assert!(
            (lo - 0.78).abs() < 1e-12 && (hi - 1.34).abs() < 1e-12,
            "{lo} {hi}"
        );
    }

    fn two_runs() -> [Curve; 2] {
        [
            curve("a", &[(100, 0.5, 1.0), (200, 0.4, 0.9)]),
            curve("b", &[(100, 0.6, 1.2), (200, 0.45, 0.8)]),
        ]
    }

    #[test]
    fn each_run_is_drawn_in_its_colour() -> Result<()> {
        plot_text::register()?;
        let (w, h) = (640u32, 320u32);
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            draw_into(&root, &two_runs()[..1], CurveMetric::BestOfK)?;
            root.present()?;
        }
        let pixels = |c: &RGBColor| rgb.chunks(3).filter(|p| p == &[c.0, c.1, c.2]).count();
        assert!(pixels(&RUN_COLOURS[0]) > 50, "run a not drawn");
        assert_eq!(pixels(&RUN_COLOURS[1]), 0, "a colour of a run not given");
        Ok(())
    }

    #[test]
    fn writes_a_png_of_the_asked_size() -> Result<()> {
        plot_text::register()?;
        let dir = tempfile::tempdir()?;
        let out = dir.path().join("c.png");
        draw_curves(&two_runs(), CurveMetric::BestOfK, (640, 320), &out)?;
        let bytes = std::fs::read(&out)?;
        assert_eq!(&bytes[1..4], b"PNG");
        // IHDR: width and height, big-endian, at bytes 16..24.
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        assert_eq!((be(&bytes[16..20]), be(&bytes[20..24])), (640, 320));
        Ok(())
    }
}
