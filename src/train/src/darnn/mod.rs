//! DA-RNN and NeuroSyM DA-RNN on the JRDB café scene (spec §8): data, metrics, training and
//! evaluation behind `neurosym-train train darnn --arch darnn|neurosym-darnn` and
//! `neurosym-train eval --dataset jrdb-cafe`.
//!
//! - [`load_cafe`]: the staged `bytes-cafe-2019-02-07_0` CSV → clusters (café objects included) →
//!   windows → chronological split (spec §8.6).
//! - [`metrics`]: RMSE, MAE (over every predicted coordinate), ADE, FDE over a whole split.
//! - [`args`]: the arguments of `train darnn`.
//! - [`trainer`]: [`DarnnTrainer`], the family as a [`crate::learner::Trainable`] (checkpoints
//!   that resume bit for bit come with the loop).
//! - [`eval`]: the `eval` report for DA-RNN model files and `cv` on the same windows.
//! - [`cafe_plot`]: `plot-cafe` (café test windows with the forecasts, CV and the ground truth),
//!   PNG; the validation curves of DA-RNN runs are `neurosym-train curves`'s, as for every family.

pub mod args;
pub mod cafe_plot;
pub mod eval;
pub mod trainer;

pub use args::{DarnnArch, DarnnArgs};
pub use trainer::DarnnTrainer;

use std::path::Path;

use anyhow::{Context, Result};
use neurosym_core::cluster::{
    ClusterBuilder, ClusterConfig, ClusterWindow, Tracks, WindowSplits, chronological_split,
    cluster_windows,
};
use neurosym_core::dataset::{CAFE_OBJECTS, JRDB_CAFE_FILE, read_jrdb};
use neurosym_core::qtc::QtcConfig;
use neurosym_core::track::Point;
use serde::{Deserialize, Serialize};

/// The `--dataset` name of the café scene.
pub const JRDB_CAFE: &str = "jrdb-cafe";

/// The café's key objects as points, in member order.
pub fn cafe_objects() -> Vec<Point> {
    CAFE_OBJECTS.iter().map(|o| [o.x, o.y]).collect()
}

/// The café scene's windows, split chronologically per cluster.
#[derive(Debug, Clone)]
pub struct CafeData {
    /// Train / val / test windows.
    pub splits: WindowSplits,
    /// Centres with at least one window.
    pub centres: usize,
}

/// Reads the café CSV under `root`, builds every centre's cluster and cuts windows of T observed
/// frames and H target steps.
pub fn load_cafe(
    root: &Path,
    cluster: ClusterConfig,
    qtc: &QtcConfig,
    obs_len: usize,
    pred_len: usize,
) -> Result<CafeData> {
    let path = root.join(JRDB_CAFE_FILE);
    let rows = read_jrdb(&path).with_context(|| format!("reading {}", path.display()))?;
    let tracks = Tracks::from_jrdb(&rows)?;
    let builder = ClusterBuilder::new(cluster, qtc)?;
    let clusters = builder.build_all(&tracks, &cafe_objects())?;
    let per: Vec<Vec<ClusterWindow>> = clusters
        .iter()
        .map(|c| cluster_windows(c, obs_len, pred_len))
        .collect();
    let centres = per.iter().filter(|w| !w.is_empty()).count();
    Ok(CafeData {
        splits: chronological_split(per),
        centres,
    })
}

/// Errors over a set of windows (metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DarnnMetrics {
    /// sqrt of the mean squared error over every predicted coordinate (windows × H × 2).
    pub rmse: f64,
    /// Mean absolute error over every predicted coordinate.
    pub mae: f64,
    /// Mean Euclidean error over windows and steps.
    pub ade: f64,
    /// Mean Euclidean error at the last step.
    pub fde: f64,
    /// Windows.
    pub n_windows: usize,
}

/// Metrics of `pred` ((windows, H, 2) row-major) against the windows' targets.
pub fn metrics(pred: &[f32], windows: &[&ClusterWindow], h: usize) -> Result<DarnnMetrics> {
    anyhow::ensure!(
        pred.len() == windows.len() * h * 2 && windows.iter().all(|w| w.target.len() == h * 2),
        "predictions and targets do not fit {} windows x {h} steps",
        windows.len()
    );
    anyhow::ensure!(!windows.is_empty() && h > 0, "no windows to evaluate");
    let (mut se, mut ae, mut de, mut fe) = (0f64, 0f64, 0f64, 0f64);
    for (i, w) in windows.iter().enumerate() {
        for s in 0..h {
            let at = (i * h + s) * 2;
            let dx = pred[at] as f64 - w.target[s * 2] as f64;
            let dy = pred[at + 1] as f64 - w.target[s * 2 + 1] as f64;
            se += dx * dx + dy * dy;
            ae += dx.abs() + dy.abs();
            let d = (dx * dx + dy * dy).sqrt();
            de += d;
            if s == h - 1 {
                fe += d;
            }
        }
    }
    let n = windows.len() as f64;
    let elems = n * h as f64 * 2.0;
    Ok(DarnnMetrics {
        rmse: (se / elems).sqrt(),
        mae: ae / elems,
        ade: de / (n * h as f64),
        fde: fe / n,
        n_windows: windows.len(),
    })
}

/// Constant-velocity predictions of the windows' centres: the last observed displacement repeated
/// for H steps; (windows, H, 2) row-major.
pub fn cv_predictions(windows: &[&ClusterWindow], h: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(windows.len() * h * 2);
    for w in windows {
        let t = w.observed.len();
        let (a, b) = (w.observed[t - 2], w.observed[t - 1]);
        let v = [b[0] - a[0], b[1] - a[1]];
        for s in 1..=h {
            out.push((b[0] + v[0] * s as f64) as f32);
            out.push((b[1] + v[1] * s as f64) as f32);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window(target: Vec<f32>, observed: Vec<Point>) -> ClusterWindow {
        ClusterWindow {
            centre_id: 1,
            start: 0,
            x: vec![],
            alpha: vec![],
            mask: vec![],
            y_hist: vec![],
            target,
            observed,
        }
    }

    #[test]
    fn metrics_follow_their_definitions() -> Result<()> {
        // Two windows, H = 2. Errors (dx, dy): w0 (3, 4), (0, 0); w1 (0, 0), (-6, 8).
        let w0 = window(vec![0.0, 0.0, 1.0, 1.0], vec![]);
        let w1 = window(vec![2.0, 2.0, 0.0, 0.0], vec![]);
        let pred = [3.0, 4.0, 1.0, 1.0, 2.0, 2.0, -6.0, 8.0];
        let m = metrics(&pred, &[&w0, &w1], 2)?;
        assert!((m.rmse - (125.0f64 / 8.0).sqrt()).abs() < 1e-12);
        assert!((m.mae - 21.0 / 8.0).abs() < 1e-12);
        assert!((m.ade - 15.0 / 4.0).abs() < 1e-12);
        assert!((m.fde - 10.0 / 2.0).abs() < 1e-12);
        assert!(metrics(&pred[..6], &[&w0, &w1], 2).is_err());
        Ok(())
    }

    #[test]
    fn cv_repeats_the_last_displacement() {
        let w = window(vec![], vec![[0.0, 0.0], [1.0, 0.5], [2.0, 1.0]]);
        assert_eq!(cv_predictions(&[&w], 2), vec![3.0, 1.5, 4.0, 2.0]);
    }
}
