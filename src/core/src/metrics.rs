//! Displacement metrics: ADE, FDE, best-of-K under two protocols, and their spreads.
//!
//! Definitions (metres; `T` = pred_len, `K` samples, `N` agent-windows in a test set):
//! - per agent and sample, `ade_sum = Σ_t ‖ŷ_t − y_t‖₂` and `fde = ‖ŷ_T − y_T‖₂`;
//! - **`scene` protocol** (Social GAN's `evaluate_model.py::evaluate_helper`): per window, the sample
//!   index minimising `Σ_agents ade_sum` is chosen for ADE, and — independently — the one minimising
//!   `Σ_agents fde` for FDE; one index for all agents of the window;
//! - **`agent` protocol** (Social-STGCNN and most later papers): the minimum over samples, per agent,
//!   independently for ADE and FDE;
//! - ADE = Σ selected `ade_sum` / (N·T), FDE = Σ selected `fde` / N;
//! - **DE-STD** = population standard deviation (divide by N) over the N agent-windows of the
//!   selected per-agent ADE (`ade_sum / T`); **FDE-STD** likewise of the selected per-agent FDE.
//!
//! And one joint metric, the **collision rate** (Weng et al., "Joint Metrics Matter", ICCV 2023):
//! per window and sample, the fraction of agent pairs whose positions at the same predicted step
//! come closer than [`COLLISION_DISTANCE`] at any of the `T` steps ([`collision_fractions`]); the
//! mean over the K samples, then over the windows with at least two agents ([`CollisionRate`]).

use crate::track::{Point, distance};

/// Which best-of-K selection is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Protocol {
    /// One sample index per window (joint), Social GAN's protocol.
    Scene,
    /// Minimum per agent.
    Agent,
}

impl std::str::FromStr for Protocol {
    type Err = crate::Error;
    fn from_str(s: &str) -> crate::Result<Self> {
        match s {
            "scene" => Ok(Self::Scene),
            "agent" => Ok(Self::Agent),
            _ => Err(crate::Error::InvalidArgument(format!(
                "unknown protocol {s:?} (scene, agent)"
            ))),
        }
    }
}

impl std::fmt::Display for Protocol {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Scene => "scene",
            Self::Agent => "agent",
        })
    }
}

/// Errors of every sample and agent of one window.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowErrors {
    /// Samples K.
    pub k: usize,
    /// Agents P.
    pub p: usize,
    /// Prediction length T.
    pub pred_len: usize,
    /// `Σ_t` displacement error, index `sample * P + agent`.
    pub ade_sum: Vec<f64>,
    /// Final displacement error, index `sample * P + agent`.
    pub fde: Vec<f64>,
}

/// Errors of K predicted futures against the ground truth.
///
/// `samples` holds `k * pred_len * p` points, sample-major then time-major
/// (`(sample * pred_len + t) * p + agent`); `gt` holds `pred_len * p` points, time-major.
pub fn window_errors(
    samples: &[Point],
    gt: &[Point],
    k: usize,
    pred_len: usize,
    p: usize,
) -> WindowErrors {
    assert_eq!(
        samples.len(),
        k * pred_len * p,
        "samples must be k * pred_len * p points"
    );
    assert_eq!(gt.len(), pred_len * p, "gt must be pred_len * p points");
    let mut ade_sum = vec![0.0; k * p];
    let mut fde = vec![0.0; k * p];
    for s in 0..k {
        for t in 0..pred_len {
            for a in 0..p {
                let d = distance(samples[(s * pred_len + t) * p + a], gt[t * p + a]);
                ade_sum[s * p + a] += d;
                if t + 1 == pred_len {
                    fde[s * p + a] = d;
                }
            }
        }
    }
    WindowErrors {
        k,
        p,
        pred_len,
        ade_sum,
        fde,
    }
}

/// Accumulates selected per-agent errors over a test set.
#[derive(Debug, Clone)]
pub struct Evaluation {
    protocol: Protocol,
    pred_len: usize,
    ade: Vec<f64>,
    fde: Vec<f64>,
    windows: usize,
}

/// The numbers reported per scene.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MetricSummary {
    /// Average displacement error, metres.
    pub ade: f64,
    /// Final displacement error, metres.
    pub fde: f64,
    /// Population std over agent-windows of the selected per-agent ADE.
    pub de_std: f64,
    /// Population std over agent-windows of the selected per-agent FDE.
    pub fde_std: f64,
    /// Windows evaluated.
    pub n_windows: usize,
    /// Agent-windows evaluated.
    pub n_agents: usize,
}

/// Index of the smallest value; the first one on ties (as `torch.min` on CPU in practice).
fn argmin(xs: impl Iterator<Item = f64>) -> usize {
    let mut best = (0, f64::INFINITY);
    for (i, x) in xs.enumerate() {
        if x < best.1 {
            best = (i, x);
        }
    }
    best.0
}

impl Evaluation {
    /// An empty accumulator.
    pub fn new(protocol: Protocol, pred_len: usize) -> Self {
        Self {
            protocol,
            pred_len,
            ade: Vec::new(),
            fde: Vec::new(),
            windows: 0,
        }
    }

    /// Adds one window's errors, selecting samples by the protocol.
    pub fn add(&mut self, e: &WindowErrors) {
        assert_eq!(
            e.pred_len, self.pred_len,
            "window errors with another pred_len"
        );
        let (k, p) = (e.k, e.p);
        let t = self.pred_len as f64;
        match self.protocol {
            Protocol::Scene => {
                let ka = argmin((0..k).map(|s| e.ade_sum[s * p..(s + 1) * p].iter().sum()));
                let kf = argmin((0..k).map(|s| e.fde[s * p..(s + 1) * p].iter().sum()));
                self.ade
                    .extend(e.ade_sum[ka * p..(ka + 1) * p].iter().map(|v| v / t));
                self.fde.extend_from_slice(&e.fde[kf * p..(kf + 1) * p]);
            }
            Protocol::Agent => {
                for a in 0..p {
                    let min_ade = (0..k)
                        .map(|s| e.ade_sum[s * p + a])
                        .fold(f64::INFINITY, f64::min);
                    let min_fde = (0..k)
                        .map(|s| e.fde[s * p + a])
                        .fold(f64::INFINITY, f64::min);
                    self.ade.push(min_ade / t);
                    self.fde.push(min_fde);
                }
            }
        }
        self.windows += 1;
    }

    /// The summary so far (zeros when empty).
    pub fn summary(&self) -> MetricSummary {
        let (ade, de_std) = mean_std(&self.ade);
        let (fde, fde_std) = mean_std(&self.fde);
        MetricSummary {
            ade,
            fde,
            de_std,
            fde_std,
            n_windows: self.windows,
            n_agents: self.ade.len(),
        }
    }
}

/// Distance below which two agents collide, metres (Weng et al. 2023).
pub const COLLISION_DISTANCE: f64 = 0.1;

/// Per sample, the fraction of the `p·(p−1)/2` agent pairs that collide: whose positions at some
/// step `t` of `0..pred_len` are less than `threshold` apart (the same step for both agents; steps
/// are not interpolated).
///
/// `samples` holds `k * pred_len * p` points, sample-major then time-major, as [`window_errors`]
/// reads them (the ground truth is `k = 1`). Returns `k` values in `[0, 1]`; empty when `p < 2`
/// (no pairs, no rate).
pub fn collision_fractions(
    samples: &[Point],
    k: usize,
    pred_len: usize,
    p: usize,
    threshold: f64,
) -> Vec<f64> {
    assert_eq!(
        samples.len(),
        k * pred_len * p,
        "samples must be k * pred_len * p points"
    );
    if p < 2 {
        return Vec::new();
    }
    let pairs = (p * (p - 1) / 2) as f64;
    let thr2 = threshold * threshold;
    (0..k)
        .map(|s| {
            let sample = &samples[s * pred_len * p..(s + 1) * pred_len * p];
            let mut colliding = 0usize;
            for i in 0..p {
                for j in i + 1..p {
                    let hit = (0..pred_len).any(|t| {
                        let (a, b) = (sample[t * p + i], sample[t * p + j]);
                        let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
                        dx * dx + dy * dy < thr2
                    });
                    colliding += usize::from(hit);
                }
            }
            colliding as f64 / pairs
        })
        .collect()
}

/// Accumulates the collision rate over windows: the mean over windows of the mean over samples of
/// [`collision_fractions`]. Windows with fewer than two agents are not counted.
#[derive(Debug, Clone, Default)]
pub struct CollisionRate {
    sum: f64,
    windows: usize,
}

/// The collision rate of a test set.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CollisionSummary {
    /// Mean over windows (with at least two agents) and samples of the colliding share of agent
    /// pairs; 0 when no window has two agents.
    pub rate: f64,
    /// Windows with at least two agents (those counted).
    pub n_windows: usize,
}

impl CollisionRate {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one window's per-sample fractions (from [`collision_fractions`]); an empty slice (one
    /// agent) is skipped.
    pub fn add(&mut self, fractions: &[f64]) {
        if fractions.is_empty() {
            return;
        }
        self.sum += fractions.iter().sum::<f64>() / fractions.len() as f64;
        self.windows += 1;
    }

    /// The rate so far.
    pub fn summary(&self) -> CollisionSummary {
        CollisionSummary {
            rate: if self.windows == 0 {
                0.0
            } else {
                self.sum / self.windows as f64
            },
            n_windows: self.windows,
        }
    }
}

/// Mean and population standard deviation (zeros for an empty slice).
pub fn mean_std(xs: &[f64]) -> (f64, f64) {
    if xs.is_empty() {
        return (0.0, 0.0);
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Sample standard deviation (divide by n − 1), used for spreads over seeds; 0 for fewer than 2.
pub fn sample_std(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return 0.0;
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two agents, pred_len 2, two samples. Ground truth: agent 0 at (0,0),(0,0); agent 1 at (10,0),(10,0).
    /// Sample 0: agent 0 off by 3-4-5 at both steps (errors 5, 5), agent 1 exact (0, 0).
    /// Sample 1: agent 0 off by 1 then 1 (1, 1), agent 1 off by 6 then 8 (6, 8).
    fn toy() -> WindowErrors {
        let gt = vec![[0.0, 0.0], [10.0, 0.0], [0.0, 0.0], [10.0, 0.0]];
        let s0 = vec![[3.0, 4.0], [10.0, 0.0], [4.0, 3.0], [10.0, 0.0]];
        let s1 = vec![[1.0, 0.0], [16.0, 0.0], [0.0, 1.0], [10.0, 8.0]];
        let samples: Vec<Point> = s0.into_iter().chain(s1).collect();
        window_errors(&samples, &gt, 2, 2, 2)
    }

    #[test]
    fn window_errors_by_hand() {
        let e = toy();
        assert_eq!(e.ade_sum, vec![10.0, 0.0, 2.0, 14.0]);
        assert_eq!(e.fde, vec![5.0, 0.0, 1.0, 8.0]);
    }

    #[test]
    fn scene_protocol_shares_one_sample_per_window() {
        let mut ev = Evaluation::new(Protocol::Scene, 2);
        ev.add(&toy());
        // ADE sums per sample: 10 + 0 = 10 vs 2 + 14 = 16 -> sample 0: per-agent ADE 5, 0.
        // FDE sums per sample: 5 + 0 = 5 vs 1 + 8 = 9 -> sample 0: 5, 0.
        let s = ev.summary();
        assert_eq!((s.ade, s.fde), (2.5, 2.5));
        assert_eq!((s.de_std, s.fde_std), (2.5, 2.5));
        assert_eq!((s.n_windows, s.n_agents), (1, 2));
    }

    #[test]
    fn agent_protocol_takes_the_minimum_per_agent() {
        let mut ev = Evaluation::new(Protocol::Agent, 2);
        ev.add(&toy());
        // agent 0: min(10, 2)/2 = 1, min(5, 1) = 1; agent 1: min(0, 14)/2 = 0, min(0, 8) = 0.
        let s = ev.summary();
        assert_eq!((s.ade, s.fde), (0.5, 0.5));
        assert_eq!((s.de_std, s.fde_std), (0.5, 0.5));
    }

    #[test]
    fn scene_protocol_may_pick_different_samples_for_ade_and_fde() {
        // One agent, pred 2, two samples: sample 0 errors (0, 4) -> ade_sum 4, fde 4;
        // sample 1 errors (3, 2) -> ade_sum 5, fde 2. ADE picks sample 0, FDE picks sample 1.
        let gt = vec![[0.0, 0.0], [0.0, 0.0]];
        let samples = vec![[0.0, 0.0], [4.0, 0.0], [3.0, 0.0], [0.0, 2.0]];
        let mut ev = Evaluation::new(Protocol::Scene, 2);
        ev.add(&window_errors(&samples, &gt, 2, 2, 1));
        let s = ev.summary();
        assert_eq!((s.ade, s.fde), (2.0, 2.0));
    }

    #[test]
    fn two_agents_crossing_through_one_point_collide() {
        // pred 3: agent 0 walks (−1,0) → (0,0) → (1,0), agent 1 (0,−1) → (0,0) → (0,1). Sample 0
        // meets at step 1; sample 1 has agent 1 one step late, (0,−2) → (0,−1) → (0,0): it passes
        // through (0,0) after agent 0 has left, the closest same-step distance is 1 m, no collision.
        let s0 = vec![
            [-1.0, 0.0],
            [0.0, -1.0],
            [0.0, 0.0],
            [0.0, 0.0],
            [1.0, 0.0],
            [0.0, 1.0],
        ];
        let s1 = vec![
            [-1.0, 0.0],
            [0.0, -2.0],
            [0.0, 0.0],
            [0.0, -1.0],
            [1.0, 0.0],
            [0.0, 0.0],
        ];
        let samples: Vec<Point> = s0.into_iter().chain(s1).collect();
        assert_eq!(
            collision_fractions(&samples, 2, 3, 2, COLLISION_DISTANCE),
            vec![1.0, 0.0]
        );
        let mut cr = CollisionRate::new();
        cr.add(&collision_fractions(&samples, 2, 3, 2, COLLISION_DISTANCE));
        assert_eq!(
            cr.summary(),
            CollisionSummary {
                rate: 0.5,
                n_windows: 1
            }
        );
    }

    #[test]
    fn three_agents_one_colliding_pair_is_one_third() {
        // pred 2, one sample: agents 0 and 1 end 0.05 m apart (collide), agent 2 far away; the
        // pair (0, 2) is exactly 0.1 m apart at step 0, which is not closer than 0.1 m.
        let s = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [0.1, 0.0],
            [0.0, 0.0],
            [0.05, 0.0],
            [5.0, 5.0],
        ];
        let f = collision_fractions(&s, 1, 2, 3, COLLISION_DISTANCE);
        assert_eq!(f.len(), 1);
        assert!((f[0] - 1.0 / 3.0).abs() < 1e-15, "{f:?}");
    }

    #[test]
    fn one_agent_windows_have_no_pairs_and_are_skipped() {
        let f = collision_fractions(&[[0.0, 0.0], [1.0, 1.0]], 1, 2, 1, COLLISION_DISTANCE);
        assert!(f.is_empty());
        let mut cr = CollisionRate::new();
        cr.add(&f);
        cr.add(&[0.0, 1.0, 1.0, 0.0]);
        cr.add(&[1.0]);
        assert_eq!(
            cr.summary(),
            CollisionSummary {
                rate: 0.75,
                n_windows: 2
            }
        );
        assert_eq!(CollisionRate::new().summary().rate, 0.0);
    }

    #[test]
    fn std_helpers() {
        assert_eq!(mean_std(&[1.0, 3.0]), (2.0, 1.0));
        assert!((sample_std(&[1.0, 3.0]) - 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(mean_std(&[]), (0.0, 0.0));
        assert_eq!(sample_std(&[4.0]), 0.0);
    }
}
