//! The constant-velocity predictor, named `cv` everywhere (trainer, evaluator, server fallback).
//!
//! Deterministic (one sample): the last observed displacement `v = p[T_obs−1] − p[T_obs−2]` is
//! repeated, `p̂[T_obs−1+k] = p[T_obs−1] + k·v` (Schöller et al. 2020, "CVM"). Sampled (K > 1
//! samples, "CVM-S"): every sample rotates `v` by an angle θ ~ N(0, σ²), σ = 25° by default, drawn
//! independently per agent and sample from the caller's seeded [`Rng`] (order: sample-major, then
//! agent). A single-point history has `v = 0` (the agent stays put).

use crate::rng::Rng;
use crate::track::Point;

/// Default standard deviation of the sampled rotation, degrees.
pub const DEFAULT_ANGLE_STD_DEG: f64 = 25.0;

/// The constant-velocity model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ConstantVelocity {
    /// σ of the rotation applied to the velocity of each sample when K > 1, degrees.
    pub angle_std_deg: f64,
}

impl Default for ConstantVelocity {
    fn default() -> Self {
        Self {
            angle_std_deg: DEFAULT_ANGLE_STD_DEG,
        }
    }
}

impl ConstantVelocity {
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
        let mut out = vec![[0.0; 2]; k * pred_len * p];
        self.predict_into(obs, obs_len, p, pred_len, k, rng, &mut out);
        out
    }

    /// As [`ConstantVelocity::predict`], writing into `out` (`k * pred_len * p` points).
    #[allow(clippy::too_many_arguments)]
    pub fn predict_into(
        &self,
        obs: &[Point],
        obs_len: usize,
        p: usize,
        pred_len: usize,
        k: usize,
        rng: &mut Rng,
        out: &mut [Point],
    ) {
        assert_eq!(obs.len(), obs_len * p, "obs must be obs_len * p points");
        assert_eq!(
            out.len(),
            k * pred_len * p,
            "out must be k * pred_len * p points"
        );
        if obs_len == 0 {
            return;
        }
        let sigma = self.angle_std_deg.to_radians();
        for s in 0..k {
            for a in 0..p {
                let last = obs[(obs_len - 1) * p + a];
                let v = if obs_len >= 2 {
                    let prev = obs[(obs_len - 2) * p + a];
                    [last[0] - prev[0], last[1] - prev[1]]
                } else {
                    [0.0, 0.0]
                };
                let v = if k > 1 {
                    let (sin, cos) = (rng.normal() * sigma).sin_cos();
                    [v[0] * cos - v[1] * sin, v[0] * sin + v[1] * cos]
                } else {
                    v
                };
                for t in 0..pred_len {
                    let f = (t + 1) as f64;
                    out[(s * pred_len + t) * p + a] = [last[0] + f * v[0], last[1] + f * v[1]];
                }
            }
        }
    }
}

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
        let cv = ConstantVelocity::default();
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
    fn single_point_history_stays_put() {
        let out = ConstantVelocity::default().predict(&[[2.0, 3.0]], 1, 1, 2, 1, &mut Rng::new(0));
        assert_eq!(out, vec![[2.0, 3.0], [2.0, 3.0]]);
    }
}
