//! `neurosym-train plot-curves`: a PNG of DA-RNN training curves, the validation metric of each
//! run's `train.log` against its iteration, one colour per run, with an optional horizontal
//! reference line (e.g. CV's value on the same split) in black.
//!
//! The image carries no text (plotters is built without a font backend, as for `plot`); the docs
//! caption it. The y axis spans the plotted values with a 5 % margin.

use std::path::PathBuf;

use anyhow::{Context, Result, ensure};
use clap::{Args, ValueEnum};
use plotters::prelude::*;

use super::trainer::ValRecord;

/// The plotted validation metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CurveMetric {
    /// Val RMSE.
    Rmse,
    /// Val ADE.
    Ade,
    /// Val FDE.
    Fde,
}

/// Arguments of `neurosym-train plot-curves`.
#[derive(Debug, Clone, Args)]
pub struct CurvesArgs {
    /// `train.log` files, comma-separated: one curve each.
    #[arg(long, value_delimiter = ',', required = true)]
    pub logs: Vec<PathBuf>,
    /// The validation metric.
    #[arg(long, value_enum, default_value_t = CurveMetric::Ade)]
    pub metric: CurveMetric,
    /// A reference value drawn as a horizontal black line (metres).
    #[arg(long)]
    pub reference: Option<f64>,
    /// Image size in pixels (width, height = width · 2 / 3).
    #[arg(long, default_value_t = 720)]
    pub width: u32,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
}

/// Curve colours, cycled.
const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// The (iteration, metric) points of a `train.log`'s validation records.
fn curve(text: &str, metric: CurveMetric) -> Vec<(f64, f64)> {
    text.lines()
        .filter_map(|l| serde_json::from_str::<ValRecord>(l).ok())
        .map(|r| {
            let v = match metric {
                CurveMetric::Rmse => r.val.rmse,
                CurveMetric::Ade => r.val.ade,
                CurveMetric::Fde => r.val.fde,
            };
            (r.iteration as f64, v)
        })
        .collect()
}

/// Runs `neurosym-train plot-curves`.
pub fn run(args: &CurvesArgs) -> Result<()> {
    let curves = args
        .logs
        .iter()
        .map(|p| {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            let c = curve(&text, args.metric);
            ensure!(!c.is_empty(), "{} has no validation records", p.display());
            Ok(c)
        })
        .collect::<Result<Vec<_>>>()?;
    let points = curves.iter().flatten();
    let x_max = points.clone().map(|p| p.0).fold(1.0, f64::max);
    let values = points.map(|p| p.1).chain(args.reference);
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let pad = ((hi - lo) * 0.05).max(1e-3);
    let area = BitMapBackend::new(&args.out, (args.width, args.width * 2 / 3)).into_drawing_area();
    area.fill(&WHITE)?;
    let inner = area.margin(10, 10, 10, 10);
    let mut chart =
        ChartBuilder::on(&inner).build_cartesian_2d(0.0..x_max, (lo - pad)..(hi + pad))?;
    if let Some(r) = args.reference {
        chart.draw_series(LineSeries::new(
            [(0.0, r), (x_max, r)],
            BLACK.stroke_width(2),
        ))?;
    }
    for (i, c) in curves.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        chart.draw_series(LineSeries::new(c.iter().copied(), colour.stroke_width(2)))?;
    }
    area.present()?;
    eprintln!("wrote {} ({} curves)", args.out.display(), curves.len());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_validation_records_and_skips_other_lines() {
        let log = "start: something\n\
            {\"iteration\":76,\"epoch\":1,\"lr\":0.001,\"train_loss\":0.5,\"val\":{\"rmse\":0.3,\"mae\":0.1,\"ade\":0.2,\"fde\":0.4,\"n_windows\":3}}\n\
            stopped early at iteration 76\n";
        assert_eq!(curve(log, CurveMetric::Ade), vec![(76.0, 0.2)]);
        assert_eq!(curve(log, CurveMetric::Fde), vec![(76.0, 0.4)]);
        assert!(curve("final val: {}", CurveMetric::Rmse).is_empty());
    }
}
