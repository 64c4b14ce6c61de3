//! `neurosym-train curves`: a PNG of validation ADE (left) and FDE (right) against training
//! iterations for one or more runs, read from the validation history in each model file's
//! manifest ([`crate::val_history`]), of any model family (SGAN family, DA-RNN). One colour per
//! run, named by the file stem, and an optional reference (e.g. constant velocity's val ADE and
//! FDE) as a black horizontal line; a title, a legend and axes with units in each panel; the text
//! in the font the binary ships.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, ensure};
use clap::Args;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::model_name;
use crate::plot_panel::emptiest_corner;
use crate::plot_text::{self, FAMILY, TITLE_LINE, draw_title};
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
    /// A reference drawn as a black horizontal line in each panel: its val ADE and FDE in
    /// metres, `ADE,FDE` (e.g. constant velocity's on the same split).
    #[arg(long, value_parser = parse_reference, value_name = "ADE,FDE")]
    pub reference: Option<(f64, f64)>,
    /// The reference's name in the legends.
    #[arg(long, default_value = "reference", requires = "reference")]
    pub reference_label: String,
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

/// A reference value per panel, drawn across each.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// Its name in the legends.
    pub label: String,
    /// Val ADE, metres.
    pub ade: f64,
    /// Val FDE, metres.
    pub fde: f64,
}

/// Parses `ADE,FDE`.
fn parse_reference(s: &str) -> Result<(f64, f64), String> {
    let values: Vec<f64> = s
        .split(',')
        .map(|v| v.trim().parse::<f64>().map_err(|e| format!("{v:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match values[..] {
        [ade, fde] if ade.is_finite() && fde.is_finite() => Ok((ade, fde)),
        _ => Err(format!("expected two finite numbers ADE,FDE, got {s:?}")),
    }
}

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

    fn of_reference(self, r: &Reference) -> f64 {
        match self {
            Axis::Ade => r.ade,
            Axis::Fde => r.fde,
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
    let reference = args.reference.map(|(ade, fde)| Reference {
        label: args.reference_label.clone(),
        ade,
        fde,
    });
    plot_text::register()?;
    let plot = Plot {
        curves: &curves,
        reference: reference.as_ref(),
        metric: args.metric,
    };
    plot.draw((args.width, args.height), &args.out)?;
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

/// What one image shows: the runs' curves of `metric` and the reference, if any.
pub struct Plot<'a> {
    /// One curve per run.
    pub curves: &'a [Curve],
    /// The horizontal reference line.
    pub reference: Option<&'a Reference>,
    /// Which validation numbers the curves are.
    pub metric: CurveMetric,
}

impl Plot<'_> {
    /// Draws the plot into the PNG `out` of `size` pixels.
    pub fn draw(&self, size: (u32, u32), out: &Path) -> Result<()> {
        let root = BitMapBackend::new(out, size).into_drawing_area();
        self.draw_into(&root)?;
        root.present()
            .with_context(|| format!("writing {}", out.display()))?;
        Ok(())
    }

    /// Draws into `root`: a title over an ADE and an FDE panel.
    fn draw_into<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let (title, body) = root.split_vertically(TITLE_LINE + 10);
        let which = match self.metric {
            CurveMetric::BestOfK => "best of K, scene protocol",
            CurveMetric::OneSample => "one sample",
        };
        draw_title(
            &title,
            &[format!("Validation ADE and FDE during training ({which})")],
        )?;
        let halves = body.split_evenly((1, 2));
        self.draw_axis(&halves[0], Axis::Ade)?;
        self.draw_axis(&halves[1], Axis::Fde)?;
        Ok(())
    }

    /// One panel: `axis` of every curve (and the reference) against iterations.
    fn draw_axis<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, axis: Axis) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let (x_max, (y_lo, y_hi)) = self.ranges(axis);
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
            .y_label_formatter(&|v| format!("{v:.3}"))
            .max_light_lines(1)
            .label_style((FAMILY, 11))
            .axis_desc_style((FAMILY, 12))
            .bold_line_style(RGBColor(215, 215, 215))
            .light_line_style(RGBColor(242, 242, 242))
            .draw()?;
        for (c, colour) in self.curves.iter().zip(RUN_COLOURS.iter().cycle()) {
            let line = c.points.iter().map(|p| (p.iteration as f64, axis.value(p)));
            let colour = *colour;
            chart
                .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))?
                .label(c.name.clone())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 16, y)], colour.stroke_width(2))
                });
            chart.draw_series(line.map(|xy| Circle::new(xy, 2, colour.filled())))?;
        }
        if let Some(r) = self.reference {
            let y = axis.of_reference(r);
            chart
                .draw_series(LineSeries::new(
                    [(0.0, y), (x_max, y)],
                    BLACK.stroke_width(2),
                ))?
                .label(r.label.clone())
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(emptiest_corner(
                &self.points(axis),
                ([0.0, y_lo], [x_max, y_hi]),
            ))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .label_font((FAMILY, 11))
            .draw()?;
        Ok(())
    }

    /// Every (iteration, value) point of `axis` in the curves.
    fn points(&self, axis: Axis) -> Vec<[f64; 2]> {
        self.curves
            .iter()
            .flat_map(|c| &c.points)
            .map(|p| [p.iteration as f64, axis.value(p)])
            .collect()
    }

    /// The x range's end (the last iteration) and the y range (every value and the reference,
    /// 5% of the span below, [`HEADROOM`] above) of `axis`.
    fn ranges(&self, axis: Axis) -> (f64, (f64, f64)) {
        let points = self.curves.iter().flat_map(|c| &c.points);
        let x_max = points
            .clone()
            .map(|p| p.iteration)
            .max()
            .unwrap_or(1)
            .max(1) as f64;
        let reference = self.reference.map(|r| axis.of_reference(r));
        let (lo, hi) = points
            .map(|p| axis.value(p))
            .chain(reference)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        let span = (hi - lo).max(0.01);
        (x_max, (lo - 0.05 * span, hi + HEADROOM * span))
    }
}

/// Free space above the highest value, as a share of the values' span: room for the legend
/// above curves that fall.
const HEADROOM: f64 = 0.35;

#[cfg(test)]
mod tests {
    use super::*;

    /// The best-of-K plot of `curves` with `reference`.
    fn plot<'a>(curves: &'a [Curve], reference: Option<&'a Reference>) -> Plot<'a> {
        Plot {
            curves,
            reference,
            metric: CurveMetric::BestOfK,
        }
    }

    /// A reference named CV.
    fn cv(ade: f64, fde: f64) -> Reference {
        Reference {
            label: "CV".into(),
            ade,
            fde,
        }
    }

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
        let runs = [a, b];
        let plot = plot(&runs, None);
        let (x, (lo, hi)) = plot.ranges(Axis::Ade);
        assert_eq!(x, 300.0);
        assert!(
            (lo - 0.39).abs() < 1e-12 && (hi - 0.67).abs() < 1e-12,
            "{lo} {hi}"
        );
        let (_, (lo, hi)) = plot.ranges(Axis::Fde);
        assert!(
            (lo - 0.78).abs() < 1e-12 && (hi - 1.34).abs() < 1e-12,
            "{lo} {hi}"
        );
    }

    #[test]
    fn the_reference_is_within_the_range_and_parsed_as_two_numbers() {
        let runs = [curve("a", &[(100, 0.5, 1.0), (200, 0.4, 0.9)])];
        let reference = cv(0.2, 1.5);
        let plot = plot(&runs, Some(&reference));
        let (_, (lo, _)) = plot.ranges(Axis::Ade);
        let (_, (_, hi)) = plot.ranges(Axis::Fde);
        assert!(lo < 0.2 && hi > 1.5, "{lo} {hi}");
        assert_eq!(parse_reference("0.198, 0.317"), Ok((0.198, 0.317)));
        for bad in ["0.2", "0.2,0.3,0.4", "a,0.3", "NaN,0.3"] {
            assert!(parse_reference(bad).is_err(), "{bad}");
        }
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
            let runs = two_runs();
            let plot = plot(&runs[..1], None);
            plot.draw_into(&root)?;
            root.present()?;
        }
        let pixels = |c: &RGBColor| rgb.chunks(3).filter(|p| p == &[c.0, c.1, c.2]).count();
        assert!(pixels(&RUN_COLOURS[0]) > 50, "run a not drawn");
        assert_eq!(pixels(&RUN_COLOURS[1]), 0, "a colour of a run not given");
        Ok(())
    }

    #[test]
    fn the_reference_is_a_black_line_across_each_panel() -> Result<()> {
        plot_text::register()?;
        let (w, h) = (640u32, 320u32);
        let runs = two_runs();
        let black_rows = |reference: Option<&Reference>| -> Result<usize> {
            let mut rgb = vec![0u8; (w * h * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                let plot = plot(&runs, reference);
                plot.draw_into(&root)?;
                root.present()?;
            }
            // Rows with a long run of black pixels in the left panel's plotting area.
            let row_black = |y: u32| {
                (80..(w / 2 - 40))
                    .filter(|&x| rgb[((y * w + x) * 3) as usize..][..3] == [0, 0, 0])
                    .count()
            };
            Ok((40..h - 50).filter(|&y| row_black(y) > 150).count())
        };
        let reference = cv(0.42, 0.85);
        assert_eq!(black_rows(None)?, 0, "a black line without a reference");
        assert!(
            black_rows(Some(&reference))? >= 1,
            "no reference line drawn"
        );
        Ok(())
    }

    #[test]
    fn writes_a_png_of_the_asked_size() -> Result<()> {
        plot_text::register()?;
        let dir = tempfile::tempdir()?;
        let out = dir.path().join("c.png");
        let runs = two_runs();
        let reference = cv(0.3, 0.7);
        let plot = plot(&runs, Some(&reference));
        plot.draw((640, 320), &out)?;
        let bytes = std::fs::read(&out)?;
        assert_eq!(&bytes[1..4], b"PNG");
        // IHDR: width and height, big-endian, at bytes 16..24.
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        assert_eq!((be(&bytes[16..20]), be(&bytes[20..24])), (640, 320));
        Ok(())
    }
}
