//! `neurosym-train plot`: a PNG of a few test windows with the observed tracks, the ground truth and
//! the K sampled futures of one or more models, side by side.
//!
//! Rows are windows, columns are models (in the order given). In every panel: observed tracks in
//! black (a dot at the last observed position), the ground-truth future in green, each model's K
//! samples as thin translucent lines (one colour per model), and a 1 m scale bar in the lower left
//! corner. All panels of a row share one square viewport, so the models can be compared by eye.
//! The samples are drawn with the evaluation's per-window seeds (`evaluate::window_seed`, the same
//! as `neurosym-train eval --seed`), so the plot shows exactly the samples the metrics scored.
//!
//! The image carries no text (plotters is built without a font backend, which would pull in system
//! font libraries); docs/results.md captions each plot.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result, ensure};
use clap::Args;
use neurosym_core::dataset::{EthUcyScene, Split, data_root};
use neurosym_core::track::Point;
use neurosym_core::window::{SceneWindow, WindowConfig, WindowSet};
use neurosym_nets::loader::load_predictor;
use neurosym_nets::predictor::{PredictJob, PredictOptions, Prediction, Predictor, PreparedScene};
use plotters::prelude::*;

use crate::evaluate::window_seed;

/// Arguments of `neurosym-train plot`.
#[derive(Debug, Clone, Args)]
pub struct PlotArgs {
    /// Model files, comma-separated: one column each, in this order.
    #[arg(long, value_delimiter = ',', required = true)]
    pub models: Vec<PathBuf>,
    /// Test scene (leave-one-out split).
    #[arg(long)]
    pub dataset: String,
    /// Predicted steps.
    #[arg(long, default_value_t = 12)]
    pub pred_len: usize,
    /// Windows to draw (rows), spread evenly over the eligible test windows.
    #[arg(long, default_value_t = 3)]
    pub windows: usize,
    /// Agents per window, at least.
    #[arg(long, default_value_t = 2)]
    pub min_agents: usize,
    /// Agents per window, at most.
    #[arg(long, default_value_t = 5)]
    pub max_agents: usize,
    /// Samples K per model.
    #[arg(long, default_value_t = 20)]
    pub samples: usize,
    /// Evaluation seed (as `neurosym-train eval --seed`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Panel size in pixels.
    #[arg(long, default_value_t = 420)]
    pub panel: u32,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
    /// Data root (holds eth_ucy/); defaults to $NEUROSYM_DATA or ../shared/datasets.
    #[arg(long, env = "NEUROSYM_DATA")]
    pub data_root: Option<PathBuf>,
}

/// Sample colours, one per model column.
const MODEL_COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
];

/// Indices of `count` windows with `min..=max` agents in which the agents move (mean ground-truth
/// path ≥ 1 m), spread evenly over the split.
pub fn pick_windows(
    windows: &[SceneWindow],
    obs_len: usize,
    min: usize,
    max: usize,
    count: usize,
) -> Vec<usize> {
    let eligible: Vec<usize> = windows
        .iter()
        .enumerate()
        .filter(|(_, w)| {
            let p = w.num_agents();
            if p < min || p > max {
                return false;
            }
            let moved: f64 = (0..p)
                .map(|a| dist(w.pos(obs_len - 1, a), w.pos(w.seq_len() - 1, a)))
                .sum();
            moved / p as f64 >= 1.0
        })
        .map(|(i, _)| i)
        .collect();
    if eligible.is_empty() || count == 0 {
        return Vec::new();
    }
    (0..count.min(eligible.len()))
        .map(|k| eligible[(2 * k + 1) * eligible.len() / (2 * count.min(eligible.len()))])
        .collect()
}

fn dist(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Runs `neurosym-train plot`.
pub fn run(args: &PlotArgs) -> Result<()> {
    ensure!(
        !args.models.is_empty() && args.models.len() <= MODEL_COLOURS.len(),
        "--models takes 1 to {} files",
        MODEL_COLOURS.len()
    );
    ensure!(
        args.samples > 0 && args.windows > 0,
        "--samples and --windows must be > 0"
    );
    let scene: EthUcyScene = args.dataset.parse().context("--dataset")?;
    let cfg = WindowConfig::sgan(args.pred_len);
    let root = data_root(args.data_root.as_deref());
    let set = WindowSet::eth_ucy(&root, scene, Split::Test, cfg)
        .with_context(|| format!("loading the {scene} test split from {}", root.display()))?;
    let models: Vec<Arc<dyn Predictor>> = args
        .models
        .iter()
        .map(|p| load_predictor(p).with_context(|| format!("loading {}", p.display())))
        .collect::<Result<_>>()?;
    let picked = pick_windows(
        &set.windows,
        cfg.obs_len,
        args.min_agents,
        args.max_agents,
        args.windows,
    );
    ensure!(
        !picked.is_empty(),
        "no {scene} test window has {}..={} moving agents",
        args.min_agents,
        args.max_agents
    );
    // predictions[row][model]
    let mut predictions: Vec<Vec<Prediction>> = Vec::new();
    for &i in &picked {
        let w = &set.windows[i];
        let prepared = PreparedScene {
            obs_len: cfg.obs_len,
            num_agents: w.num_agents(),
            positions: w.head(cfg.obs_len).to_vec(),
            static_objects: Vec::new(),
        };
        let job = PredictJob {
            scene: &prepared,
            options: PredictOptions {
                samples: args.samples,
                horizon: cfg.pred_len,
                // The seed `evaluate_windows` gives window i of this scene's stream.
                seed: window_seed(args.seed, scene as u64, i),
            },
        };
        let row = models
            .iter()
            .map(|m| {
                m.predict_batch(std::slice::from_ref(&job))?
                    .pop()
                    .context("no prediction")
            })
            .collect::<Result<Vec<_>>>()?;
        predictions.push(row);
    }
    let (cols, rows) = (models.len() as u32, picked.len() as u32);
    let root_area =
        BitMapBackend::new(&args.out, (cols * args.panel, rows * args.panel)).into_drawing_area();
    root_area.fill(&WHITE)?;
    let panels = root_area.split_evenly((rows as usize, cols as usize));
    for (r, &i) in picked.iter().enumerate() {
        let w = &set.windows[i];
        let (lo, hi) = viewport(w, &predictions[r]);
        for (c, pred) in predictions[r].iter().enumerate() {
            let area = &panels[r * cols as usize + c];
            draw_panel(area, w, cfg.obs_len, pred, MODEL_COLOURS[c], lo, hi)?;
        }
    }
    root_area.present()?;
    eprintln!(
        "wrote {} ({} windows of {scene}: {:?}; columns: {})",
        args.out.display(),
        picked.len(),
        picked,
        args.models
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

/// A square viewport around every point of the window and of the row's predictions, with a margin.
fn viewport(w: &SceneWindow, row: &[Prediction]) -> (Point, Point) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let points = w
        .positions
        .iter()
        .chain(row.iter().flat_map(|p| p.positions.iter()));
    for p in points {
        for d in 0..2 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let side = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(2.0) * 1.1;
    let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    (
        [centre[0] - side / 2.0, centre[1] - side / 2.0],
        [centre[0] + side / 2.0, centre[1] + side / 2.0],
    )
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    w: &SceneWindow,
    obs_len: usize,
    pred: &Prediction,
    colour: RGBColor,
    lo: Point,
    hi: Point,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let margin = 6;
    let inner = area.margin(margin, margin, margin, margin);
    inner.fill(&RGBColor(250, 250, 250))?;
    let mut chart = ChartBuilder::on(&inner).build_cartesian_2d(lo[0]..hi[0], lo[1]..hi[1])?;
    let p = w.num_agents();
    let seq = w.seq_len();
    let gray = RGBColor(225, 225, 225);
    // A 1 m grid.
    let (x0, x1) = (lo[0].floor() as i64, hi[0].ceil() as i64);
    let (y0, y1) = (lo[1].floor() as i64, hi[1].ceil() as i64);
    for x in x0..=x1 {
        chart.draw_series(LineSeries::new(
            [(x as f64, lo[1]), (x as f64, hi[1])],
            gray.stroke_width(1),
        ))?;
    }
    for y in y0..=y1 {
        chart.draw_series(LineSeries::new(
            [(lo[0], y as f64), (hi[0], y as f64)],
            gray.stroke_width(1),
        ))?;
    }
    // Samples first, so the tracks stay visible on top.
    let sample_style = colour.mix(0.35).stroke_width(1);
    for a in 0..p {
        for s in 0..pred.samples {
            let start = w.pos(obs_len - 1, a);
            let line = std::iter::once(start)
                .chain((0..pred.horizon).map(|t| pred.at(s, t, a)))
                .map(|q| (q[0], q[1]));
            chart.draw_series(LineSeries::new(line, sample_style))?;
        }
    }
    let green = RGBColor(44, 160, 44);
    for a in 0..p {
        let gt = (obs_len - 1..seq)
            .map(|t| w.pos(t, a))
            .map(|q| (q[0], q[1]));
        chart.draw_series(LineSeries::new(gt, green.stroke_width(3)))?;
        let obs = (0..obs_len).map(|t| w.pos(t, a)).map(|q| (q[0], q[1]));
        chart.draw_series(LineSeries::new(obs, BLACK.stroke_width(3)))?;
        let last = w.pos(obs_len - 1, a);
        chart.draw_series(std::iter::once(Circle::new(
            (last[0], last[1]),
            4,
            BLACK.filled(),
        )))?;
    }
    // 1 m scale bar, lower left.
    let side = hi[0] - lo[0];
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

    fn window(moves: &[f64]) -> SceneWindow {
        // Agents walk along x at their own speed for 20 frames.
        let p = moves.len();
        let positions = (0..20)
            .flat_map(|t| moves.iter().map(move |&v| [v * t as f64, 0.0]))
            .collect();
        SceneWindow {
            source: 0,
            start_frame: 0,
            agent_ids: (0..p as i64).collect(),
            positions,
            non_linear: vec![false; p],
        }
    }

    #[test]
    fn picks_moving_windows_of_the_right_size_evenly() {
        let windows = vec![
            window(&[0.2, 0.2]), // 0: eligible (moves 2.2 m)
            window(&[0.0, 0.0]), // 1: standing still
            window(&[0.2]),      // 2: too few agents
            window(&[0.2, 0.3]), // 3: eligible
            window(&[0.2; 6]),   // 4: too many
            window(&[0.1, 0.2]), // 5: eligible
        ];
        assert_eq!(pick_windows(&windows, 8, 2, 5, 3), vec![0, 3, 5]);
        assert_eq!(pick_windows(&windows, 8, 2, 5, 1), vec![3]);
        assert!(pick_windows(&windows, 8, 7, 9, 2).is_empty());
    }
}
