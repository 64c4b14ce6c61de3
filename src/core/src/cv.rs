//! The constant-velocity predictor, named `cv` everywhere (trainer, evaluator, server fallback).
//!
//! Deterministic (one sample): the last observed displacement `v = p[T_obs−1] − p[T_obs−2]` is
//! repeated, `p̂[T_obs−1+k] = p[T_obs−1] + k·v` (Schöller et al. 2020, "CVM"). Sampled (K > 1
//! samples, "CV-S"): every sample rotates `v` by an angle θ ~ N(0, σ_θ²) and scales it by a speed
//! factor `max(0, f)`, f ~ N(1, σ_s²), both drawn independently per agent and sample from the
//! caller's seeded [`Rng`] (order: sample-major, then agent; per agent θ first, then f, and f only
//! when σ_s > 0, so σ_s = 0 draws exactly Schöller's CVM-S stream). A single-point history has
//! `v = 0` (the agent stays put).
//!
//! The spread is a parameter ([`ConstantVelocity::angle_std_deg`], [`ConstantVelocity::speed_std`]).
//! Schöller's CVM-S is σ_θ = 25°, σ_s = 0 ([`ConstantVelocity::SCHOLLER`]); the defaults are the
//! values chosen on the ETH/UCY leave-one-out **train** splits by `neurosym-train tune-cv`
//! ([`ConstantVelocity::tuned`], docs/results.md "CV-S tuned on the train splits").

use crate::rng::Rng;
use crate::track::Point;

use crate::metrics::Protocol;

/// The constant-velocity model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ConstantVelocity {
    /// σ of the rotation applied to the velocity of each sample when K > 1, degrees.
    pub angle_std_deg: f64,
    /// σ of the speed factor (mean 1, clamped at 0) applied to each sample when K > 1.
    pub speed_std: f64,
}

/// The default is the spread tuned for the scene protocol at pred 12 (the server's `cv`).
impl Default for ConstantVelocity {
    fn default() -> Self {
        Self::tuned(Protocol::Scene, 12)
    }
}

impl ConstantVelocity {
    /// Schöller et al.'s CVM-S: θ ~ N(0, 25°), no speed spread.
    pub const SCHOLLER: Self = Self {
        angle_std_deg: 25.0,
        speed_std: 0.0,
    };

    /// The spread chosen on the leave-one-out train splits (lowest mean over the five splits of
    /// best-of-20 ADE) for `protocol` and horizon `pred_len`: pred 8's values for `pred_len <= 10`,
    /// pred 12's above. See docs/results.md, "CV-S tuned on the train splits".
    pub fn tuned(protocol: Protocol, pred_len: usize) -> Self {
        let (angle_std_deg, speed_std) = match (protocol, pred_len <= 10) {
            (Protocol::Scene, false) => TUNED_SCENE_12,
            (Protocol::Scene, true) => TUNED_SCENE_8,
            (Protocol::Agent, false) => TUNED_AGENT_12,
            (Protocol::Agent, true) => TUNED_AGENT_8,
        };
        Self {
            angle_std_deg,
            speed_std,
        }
    }

    /// Predicts `k` futures of `pred_len` steps for `p` agents from `obs_len` observed frames.
    ///
    /// `obs` is time-major (`t * p + agent`, `obs_len * p` points); the result is sample-major then
    /// time-major (`(sample * pred_len + t) * p + agent`), as [`crate::metrics::window_errors`] reads it.
    /// With `k == 1` the prediction is deterministic and `rng` is not used.
    pub fn predict(
        &self,
        obs: &[Point],
        obs_len: usize,
        p: usize,
        pred_len: usize,
        k: usize,
        rng: &mut Rng,
    ) -> Vec<Point> {
        let sigma = self.angle_std_deg.to_radians();
        let speed_std = self.speed_std;
        linear_futures(obs, obs_len, p, pred_len, k, |_, track| {
            let n = track.len();
            let v = if n >= 2 {
                let (last, prev) = (track[n - 1], track[n - 2]);
                [last[0] - prev[0], last[1] - prev[1]]
            } else {
                [0.0, 0.0]
            };
            if k == 1 {
                return v;
            }
            let (sin, cos) = (rng.normal() * sigma).sin_cos();
            let f = if speed_std > 0.0 {
                (1.0 + speed_std * rng.normal()).max(0.0)
            } else {
                1.0
            };
            [f * (v[0] * cos - v[1] * sin), f * (v[0] * sin + v[1] * cos)]
        })
    }
}

/// `k` straight-line futures of `pred_len` steps for `p` agents from `obs_len` observed frames
/// (`obs` time-major, `t * p + agent`): each agent moves from its last observed position by
/// `step(sample, track)` per step, `track` its observed positions; `step` is called sample-major,
/// then agent (the order of the callers' random draws). Layout as [`ConstantVelocity::predict`];
/// all zeros without an observed frame.
pub(crate) fn linear_futures(
    obs: &[Point],
    obs_len: usize,
    p: usize,
    pred_len: usize,
    k: usize,
    mut step: impl FnMut(usize, &[Point]) -> Point,
) -> Vec<Point> {
    assert_eq!(obs.len(), obs_len * p, "obs must be obs_len * p points");
    let mut out = vec![[0.0; 2]; k * pred_len * p];
    if obs_len == 0 {
        return out;
    }
    // Agent-major in one buffer: each agent's track is a slice, one allocation per call.
    let tracks: Vec<Point> = (0..p)
        .flat_map(|a| (0..obs_len).map(move |t| obs[t * p + a]))
        .collect();
    for s in 0..k {
        for (a, track) in tracks.chunks_exact(obs_len).enumerate() {
            let last = track[obs_len - 1];
            let v = step(s, track);
            for t in 0..pred_len {
                let f = (t + 1) as f64;
                out[(s * pred_len + t) * p + a] = [last[0] + f * v[0], last[1] + f * v[1]];
            }
        }
    }
    out
}

/// Tuned (angle σ degrees, speed σ) for the scene protocol at pred 12.
const TUNED_SCENE_12: (f64, f64) = (5.0, 0.05);
/// Tuned (angle σ degrees, speed σ) for the scene protocol at pred 8.
const TUNED_SCENE_8: (f64, f64) = (5.0, 0.025);
/// Tuned (angle σ degrees, speed σ) for the agent protocol at pred 12.
const TUNED_AGENT_12: (f64, f64) = (15.0, 0.25);
/// Tuned (angle σ degrees, speed σ) for the agent protocol at pred 8.
const TUNED_AGENT_8: (f64, f64) = (12.0, 0.175);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_repeats_the_last_displacement() {
        // Two agents, 3 observed frames. Agent 0 moves +1 in x per step, agent 1 changes velocity:
        // last displacement (0, 2).
        let obs = vec![
            [0.0, 0.0],
            [5.0, 0.0],
            [1.0, 0.0],
            [5.0, 1.0],
            [2.0, 0.0],
            [5.0, 3.0],
        ];
        let out = ConstantVelocity::default().predict(&obs, 3, 2, 2, 1, &mut Rng::new(0));
        assert_eq!(out, vec![[3.0, 0.0], [5.0, 5.0], [4.0, 0.0], [5.0, 7.0]]);
    }

    #[test]
    fn sampled_rotates_but_keeps_speed_and_is_seeded() {
        let obs = vec![[0.0, 0.0], [1.0, 0.0]];
        let cv = ConstantVelocity::SCHOLLER;
        let a = cv.predict(&obs, 2, 1, 3, 20, &mut Rng::new(5));
        let b = cv.predict(&obs, 2, 1, 3, 20, &mut Rng::new(5));
        assert_eq!(a, b);
        let c = cv.predict(&obs, 2, 1, 3, 20, &mut Rng::new(6));
        assert_ne!(a, c);
        let mut distinct = 0;
        for s in 0..20 {
            let p = a[s * 3 + 2]; // third step of sample s
            let speed = (p[0] - 1.0).hypot(p[1]) / 3.0;
            assert!((speed - 1.0).abs() < 1e-12);
            if p[1].abs() > 1e-6 {
                distinct += 1;
            }
        }
        assert!(distinct >= 19);
    }

    #[test]
    fn speed_spread_scales_the_step_and_zero_spread_is_cv() {
        let obs = vec![[0.0, 0.0], [1.0, 0.0]];
        let cv = ConstantVelocity {
            angle_std_deg: 0.0,
            speed_std: 0.2,
        };
        let a = cv.predict(&obs, 2, 1, 2, 50, &mut Rng::new(1));
        // Speed factor f of sample s: its first step is 1 + f, its second 1 + 2f, on the x axis.
        let factors: Vec<f64> = (0..50).map(|s| a[s * 2][0] - 1.0).collect();
        for (s, f) in factors.iter().enumerate() {
            assert_eq!((a[s * 2][1], a[s * 2 + 1][1]), (0.0, 0.0));
            assert!(*f >= 0.0);
            assert!((a[s * 2 + 1][0] - 1.0 - 2.0 * f).abs() < 1e-12);
        }
        let mean = factors.iter().sum::<f64>() / 50.0;
        assert!((mean - 1.0).abs() < 0.1, "mean speed factor {mean}");
        assert!(factors.iter().any(|f| (f - 1.0).abs() > 0.05));
        let none = ConstantVelocity {
            angle_std_deg: 0.0,
            speed_std: 0.0,
        };
        let b = none.predict(&obs, 2, 1, 2, 3, &mut Rng::new(1));
        assert_eq!(b, [[2.0, 0.0], [3.0, 0.0]].repeat(3));
    }

    #[test]
    fn zero_speed_spread_draws_the_scholler_stream() {
        // σ_s = 0 draws one normal per agent and sample, as before the speed spread existed.
        let obs = vec![[0.0, 0.0], [1.0, 0.0]];
        let a = ConstantVelocity::SCHOLLER.predict(&obs, 2, 1, 1, 4, &mut Rng::new(9));
        let mut rng = Rng::new(9);
        assert_eq!(a.len(), 4);
        for p in &a {
            let (sin, cos) = (rng.normal() * 25f64.to_radians()).sin_cos();
            assert!((p[1] - sin).abs() < 1e-15 && (p[0] - 1.0 - cos).abs() < 1e-15);
        }
    }

    #[test]
    fn single_point_history_stays_put() {
        let out = ConstantVelocity::default().predict(&[[2.0, 3.0]], 1, 1, 2, 1, &mut Rng::new(0));
        assert_eq!(out, vec![[2.0, 3.0], [2.0, 3.0]]);
    }
}
