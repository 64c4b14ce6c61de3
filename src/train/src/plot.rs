//! `neurosym-train plot`: a PNG of a few test windows with the observed tracks, the ground truth and
//! the K sampled futures of one or more models, side by side.
//!
//! Rows are windows, columns are models (in the order given; `cv` is constant velocity, sampled
//! as CV-S with the tuned spread when K > 1, exactly as `neurosym-train eval --model cv`). Every
//! panel has a title (model, scene, window index, and that window's best-of-K ADE/FDE of the
//! model, scene protocol), a legend (observed, ground truth, the model's samples) and axes in
//! metres (tick labels, a grid). In every panel: observed tracks in black (a dot at the last
//! observed position), the ground-truth future in green, each model's K samples as thin
//! translucent lines (one colour per model). All panels of a row show the same region at equal
//! metres per pixel on both axes, so the models can be compared by eye. The samples are drawn
//! with the evaluation's per-window seeds (`evaluate::window_seed`, the same as
//! `neurosym-train eval --seed`), so the plot shows, and its titles score, exactly the samples the
//! metrics scored.
//!
//! The text is drawn with the font the binary ships (`plot_text`), not a system font.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, ensure};
use clap::Args;
use neurosym_core::cafe_windows::cafe_windows;
use neurosym_core::cv::ConstantVelocity;
use neurosym_core::dataset::{EthUcyScene, Split, data_root};
use neurosym_core::metrics::{Evaluation, MetricSummary, Protocol, window_errors};
use neurosym_core::mode_metrics::{ModeEvaluation, mode_errors};
use neurosym_core::modes::{ModeConfig, scene_modes};
use neurosym_core::track::Point;
use neurosym_core::window::{SceneWindow, WindowConfig, WindowSet};
use neurosym_nets::predictor::{PredictJob, PredictOptions, Prediction, Predictor, PreparedScene};
use plotters::prelude::*;

use crate::eval::load_model;
use crate::evaluate::window_seed;
use crate::plot_panel::{Panel, draw_panel};
use crate::plot_text;

/// Arguments of `neurosym-train plot`.
#[derive(Debug, Clone, Args)]
pub struct PlotArgs {
    /// Models, comma-separated: one column each, in this order. `cv` (constant velocity; CV-S
    /// with the tuned spread when --samples > 1, as `eval --model cv`) or a model file.
    #[arg(long, value_delimiter = ',', required = true)]
    pub models: Vec<String>,
    /// Test scene (leave-one-out split), or `cafe` (the JRDB café's test windows, split in time).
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
    /// Draw each person's K modes (reduced from --draws draws, the server's default rule)
    /// instead of the samples: wider and darker lines are likelier, with the confidence at the
    /// end.
    #[arg(long)]
    pub modes: Option<usize>,
    /// Joint draws M the modes are reduced from.
    #[arg(long, default_value_t = 200)]
    pub draws: usize,
    /// Panel size in pixels.
    #[arg(long, default_value_t = 480)]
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

/// A model column: its name (the file stem, or `cv`) and the predictor.
struct Column {
    name: String,
    predictor: Arc<dyn Predictor>,
}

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
        "--models takes 1 to {} models",
        MODEL_COLOURS.len()
    );
    ensure!(
        args.samples > 0 && args.windows > 0 && args.panel >= 200,
        "--samples and --windows must be > 0, --panel at least 200 pixels"
    );
    plot_text::register()?;
    let cfg = WindowConfig::sgan(args.pred_len);
    let root = data_root(args.data_root.as_deref());
    let (scene, stream, windows) = test_windows(&args.dataset, &root, &cfg)?;
    let columns = load_columns(&args.models, args.pred_len)?;
    let picked = pick_windows(
        &windows,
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
    // predictions[row][column]
    let predictions = picked
        .iter()
        .map(|&i| {
            columns
                .iter()
                .map(|c| {
                    let seed = window_seed(args.seed, stream, i);
                    let draws = args.modes.map_or(args.samples, |k| args.draws.max(k));
                    predict_window(c.predictor.as_ref(), &windows[i], &cfg, draws, seed)
                })
                .collect::<Result<Vec<_>>>()
        })
        .collect::<Result<Vec<_>>>()?;
    draw(
        args,
        &scene,
        &windows,
        &cfg,
        &picked,
        &columns,
        &predictions,
    )?;
    eprintln!(
        "wrote {} ({} windows of {scene}: {:?}; columns: {})",
        args.out.display(),
        picked.len(),
        picked,
        args.models.join(", ")
    );
    Ok(())
}

/// The test windows of `--dataset` (a scene, or `cafe`): its name, seed stream and windows.
fn test_windows(
    dataset: &str,
    root: &Path,
    cfg: &WindowConfig,
) -> Result<(String, u64, Vec<SceneWindow>)> {
    if dataset == "cafe" {
        return Ok(("cafe".into(), 100, cafe_windows(root, Split::Test, cfg, 0)?));
    }
    let scene: EthUcyScene = dataset.parse().context("--dataset")?;
    let set = WindowSet::eth_ucy(root, scene, Split::Test, *cfg)
        .with_context(|| format!("loading the {scene} test split from {}", root.display()))?;
    Ok((scene.name().into(), scene as u64, set.windows))
}

/// Loads the models of `--models`.
fn load_columns(specs: &[String], pred_len: usize) -> Result<Vec<Column>> {
    let cv = ConstantVelocity::tuned(Protocol::Scene, pred_len);
    specs
        .iter()
        .map(|spec| {
            Ok(Column {
                name: model_name(spec),
                predictor: load_model(spec, pred_len, cv)?,
            })
        })
        .collect()
}

/// The name a column's title and legend give a model: `cv`, or the model file's stem.
pub fn model_name(spec: &str) -> String {
    if spec == "cv" {
        return spec.to_string();
    }
    Path::new(spec)
        .file_stem()
        .map_or_else(|| spec.to_string(), |s| s.to_string_lossy().into_owned())
}

/// The K samples of `predictor` for window `w`, drawn with `seed` (the evaluation's seed of the
/// window: [`window_seed`]).
pub fn predict_window(
    predictor: &dyn Predictor,
    w: &SceneWindow,
    cfg: &WindowConfig,
    samples: usize,
    seed: u64,
) -> Result<Prediction> {
    let prepared = PreparedScene {
        obs_len: cfg.obs_len,
        num_agents: w.num_agents(),
        positions: w.head(cfg.obs_len).to_vec(),
        static_objects: Vec::new(),
    };
    let job = PredictJob {
        scene: &prepared,
        options: PredictOptions {
            samples,
            horizon: cfg.pred_len,
            seed,
        },
    };
    predictor
        .predict_batch(std::slice::from_ref(&job))?
        .pop()
        .context("the model returned no prediction")
}

/// The best-of-K ADE/FDE (scene protocol) of `pred` on window `w`: the evaluation's numbers for
/// this window alone.
pub fn window_metrics(w: &SceneWindow, pred: &Prediction, cfg: &WindowConfig) -> MetricSummary {
    let errors = window_errors(
        &pred.positions,
        w.tail(cfg.obs_len),
        pred.samples,
        cfg.pred_len,
        w.num_agents(),
    );
    let mut ev = Evaluation::new(Protocol::Scene, cfg.pred_len);
    ev.add(&errors);
    ev.summary()
}

/// Draws the grid of panels into `args.out`.
fn draw(
    args: &PlotArgs,
    scene: &str,
    windows: &[SceneWindow],
    cfg: &WindowConfig,
    picked: &[usize],
    columns: &[Column],
    predictions: &[Vec<Prediction>],
) -> Result<()> {
    let (cols, rows) = (columns.len(), picked.len());
    let size = (cols as u32 * args.panel, rows as u32 * args.panel);
    let root_area = BitMapBackend::new(&args.out, size).into_drawing_area();
    root_area.fill(&WHITE)?;
    let areas = root_area.split_evenly((rows, cols));
    for (r, &i) in picked.iter().enumerate() {
        let w = &windows[i];
        let viewport = viewport(w, &predictions[r]);
        for (c, pred) in predictions[r].iter().enumerate() {
            let head = format!("{}: {scene} test window {i}", columns[c].name);
            let panel = match args.modes {
                Some(k) => modes_panel(w, pred, cfg, k, head)?,
                None => {
                    let m = window_metrics(w, pred, cfg);
                    let score = format!(
                        "ADE {:.3} m, FDE {:.3} m (best of {}, scene)",
                        m.ade, m.fde, pred.samples
                    );
                    let label = format!("{} samples (K = {})", columns[c].name, pred.samples);
                    Panel {
                        window: w,
                        obs_len: cfg.obs_len,
                        prediction: pred,
                        colour: MODEL_COLOURS[c],
                        title: vec![head, score],
                        samples_label: label,
                        viewport,
                        modes: None,
                    }
                }
            };
            let panel = Panel {
                colour: MODEL_COLOURS[c],
                viewport,
                ..panel
            };
            draw_panel(&areas[r * cols + c], &panel)?;
        }
    }
    root_area
        .present()
        .with_context(|| format!("writing {}", args.out.display()))?;
    Ok(())
}

/// The panel of window `w` with each person's `k` modes of `pred` and, in its title, their
/// minADE / minFDE / brier-minFDE on this window.
fn modes_panel<'a>(
    w: &'a SceneWindow,
    pred: &'a Prediction,
    cfg: &WindowConfig,
    k: usize,
    head: String,
) -> Result<Panel<'a>> {
    let reduction = ModeConfig {
        k,
        ..ModeConfig::default()
    };
    let p = w.num_agents();
    let modes = scene_modes(&pred.positions, cfg.pred_len, p, &reduction)?;
    let truth = w.tail(cfg.obs_len);
    let mut ev = ModeEvaluation::default();
    for (a, m) in modes.iter().enumerate() {
        let gt: Vec<Point> = (0..cfg.pred_len).map(|t| truth[t * p + a]).collect();
        if let Some(e) = mode_errors(m, &gt) {
            ev.add(&e);
        }
    }
    let s = ev.summary(k);
    Ok(Panel {
        window: w,
        obs_len: cfg.obs_len,
        prediction: pred,
        colour: MODEL_COLOURS[0],
        title: vec![
            head,
            format!(
                "minADE {:.2}, minFDE {:.2}, brier-minFDE {:.2} m (K = {k})",
                s.min_ade, s.min_fde, s.brier_min_fde
            ),
        ],
        samples_label: format!("modes from {} draws (width: confidence)", pred.samples),
        viewport: ([0.0; 2], [1.0; 2]),
        modes: Some(modes),
    })
}

/// A square region around every point of the window and of the row's predictions, with a margin.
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

    #[test]
    fn model_names_are_file_stems_or_cv() {
        assert_eq!(model_name("cv"), "cv");
        assert_eq!(
            model_name("runs/recipe/zara1_12_recipe_s0.safetensors"),
            "zara1_12_recipe_s0"
        );
    }

    /// The titles' per-window scores are the evaluation's: over a run of windows, their
    /// agent-weighted mean is what `evaluate_windows` reports for the same windows and seed.
    #[test]
    fn window_scores_add_up_to_the_evaluation() -> Result<()> {
        use crate::evaluate::evaluate_windows;
        use neurosym_nets::predictor::CvPredictor;
        let cfg = WindowConfig::sgan(12);
        let scene = EthUcyScene::Zara1;
        let set = WindowSet::eth_ucy(&data_root(None), scene, Split::Test, cfg)?;
        let windows = &set.windows[..40];
        let cv =
            CvPredictor::new(0.4, 8, 12).with_model(ConstantVelocity::tuned(Protocol::Scene, 12));
        let (seed, stream) = (7, scene as u64);
        let (mut ade, mut fde, mut agents) = (0.0, 0.0, 0usize);
        for (i, w) in windows.iter().enumerate() {
            let pred = predict_window(&cv, w, &cfg, 20, window_seed(seed, stream, i))?;
            let m = window_metrics(w, &pred, &cfg);
            assert_eq!((m.n_windows, m.n_agents), (1, w.num_agents()));
            ade += m.ade * m.n_agents as f64;
            fde += m.fde * m.n_agents as f64;
            agents += m.n_agents;
        }
        let all = evaluate_windows(&cv, windows, &cfg, 20, Protocol::Scene, seed, stream)?;
        assert_eq!(all.n_agents, agents);
        assert!(
            (ade / agents as f64 - all.ade).abs() < 1e-12,
            "{} vs {}",
            ade / agents as f64,
            all.ade
        );
        assert!((fde / agents as f64 - all.fde).abs() < 1e-12);
        Ok(())
    }

    /// A panel grid of `cv` on two windows is a PNG of two panels' size.
    #[test]
    fn writes_a_png_of_the_grid_size() -> Result<()> {
        let dir = tempfile::tempdir()?;
        let out = dir.path().join("p.png");
        let args = PlotArgs {
            models: vec!["cv".into(), "cv".into()],
            dataset: "zara1".into(),
            pred_len: 12,
            windows: 2,
            min_agents: 2,
            max_agents: 5,
            samples: 5,
            seed: 0,
            panel: 300,
            modes: None,
            draws: 200,
            out: out.clone(),
            data_root: None,
        };
        run(&args)?;
        let bytes = std::fs::read(&out)?;
        assert_eq!(&bytes[1..4], b"PNG");
        // IHDR: width and height, big-endian, at bytes 16..24.
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        assert_eq!((be(&bytes[16..20]), be(&bytes[20..24])), (600, 600));
        Ok(())
    }
}
