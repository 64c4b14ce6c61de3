//! Hand-made fans: constant velocity with a fixed or fitted spread, the baselines of
//! ../shared/spec/anchors.md §2.6 that every learned model is reported next to.
//!
//! - [`Fan::Fixed`] (STGAT's "uniform predictor", `fan`): sample `k` rotates the last observed
//!   displacement by the `k`-th of {0°, ±25°, ±50°} and scales it by one of {1, 0.75, 1.25, 0.25}
//!   (angles outer, speeds inner; sample 0 is plain CV), **the same offset for every agent** of
//!   the scene, so the fan is one joint draw per sample; beyond 20 samples the fan repeats.
//! - [`Fan::Speed`] (Social-STGCNN issue #47, `speed-fan`): per agent, a normal distribution fitted
//!   to its observed step speeds (mean and population σ of `|p[t] − p[t−1]|`); each sample moves
//!   along the last displacement's heading at a speed drawn from it (clamped at 0), drawn per agent
//!   and sample from the caller's seeded [`Rng`] (sample-major, then agent). With one sample it is
//!   plain CV.
//!
//! Output layout as [`crate::cv::ConstantVelocity::predict`]: `(sample * pred_len + t) * p + agent`.

use crate::cv::linear_futures;
use crate::rng::Rng;
use crate::track::Point;

/// The fixed fan's headings, degrees.
pub const FAN_ANGLES_DEG: [f64; 5] = [0.0, 25.0, -25.0, 50.0, -50.0];
/// The fixed fan's speed factors.
pub const FAN_SPEEDS: [f64; 4] = [1.0, 0.75, 1.25, 0.25];

/// A hand-made fan. See the module docs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fan {
    /// 20 fixed (heading, speed) offsets shared by every agent of a sample.
    Fixed,
    /// Speeds drawn from a normal fitted to each agent's observed speeds.
    Speed,
}

impl Fan {
    /// The model name the fan is served and evaluated as.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fixed => "fan",
            Self::Speed => "speed-fan",
        }
    }

    /// Predicts `k` futures of `pred_len` steps for `p` agents from `obs_len` observed frames
    /// (`obs` time-major, `t * p + agent`).
    pub fn predict(
        self,
        obs: &[Point],
        obs_len: usize,
        p: usize,
        pred_len: usize,
        k: usize,
        rng: &mut Rng,
    ) -> Vec<Point> {
        linear_futures(obs, obs_len, p, pred_len, k, |s, track| {
            self.step(track, s, k, rng)
        })
    }

    /// The displacement per step in sample `s` of `k` of an agent observed at `track`.
    fn step(self, track: &[Point], s: usize, k: usize, rng: &mut Rng) -> Point {
        let n = track.len();
        let v = if n >= 2 {
            let (last, prev) = (track[n - 1], track[n - 2]);
            [last[0] - prev[0], last[1] - prev[1]]
        } else {
            return [0.0, 0.0];
        };
        match self {
            Self::Fixed => {
                let i = s % (FAN_ANGLES_DEG.len() * FAN_SPEEDS.len());
                let angle = FAN_ANGLES_DEG[i / FAN_SPEEDS.len()].to_radians();
                let f = FAN_SPEEDS[i % FAN_SPEEDS.len()];
                let (sin, cos) = angle.sin_cos();
                [f * (v[0] * cos - v[1] * sin), f * (v[0] * sin + v[1] * cos)]
            }
            Self::Speed if k == 1 => v,
            Self::Speed => {
                let speeds: Vec<f64> = track
                    .windows(2)
                    .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
                    .collect();
                let (mean, std) = crate::metrics::mean_std(&speeds);
                let speed = (mean + std * rng.normal()).max(0.0);
                let norm = v[0].hypot(v[1]);
                if norm > 0.0 {
                    [v[0] / norm * speed, v[1] / norm * speed]
                } else {
                    [0.0, 0.0]
                }
            }
        }
    }
}

impl std::str::FromStr for Fan {
    type Err = crate::Error;
    fn from_str(s: &str) -> crate::Result<Self> {
        match s {
            "fan" => Ok(Self::Fixed),
            "speed-fan" => Ok(Self::Speed),
            _ => Err(crate::Error::InvalidArgument(format!(
                "unknown fan {s:?} (fan, speed-fan)"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two agents walking +x at 0.4 and 0.2 m per step over 8 frames.
    fn obs() -> Vec<Point> {
        (0..8)
            .flat_map(|t| [[0.4 * t as f64, 0.0], [0.2 * t as f64, 5.0]])
            .collect()
    }

    #[test]
    fn the_fixed_fan_shares_its_offsets_and_starts_with_cv() {
        let out = Fan::Fixed.predict(&obs(), 8, 2, 2, 20, &mut Rng::new(0));
        let at = |s: usize, t: usize, a: usize| out[(s * 2 + t) * 2 + a];
        // Sample 0: plain CV.
        assert!((at(0, 0, 0)[0] - 3.2).abs() < 1e-12 && at(0, 0, 0)[1].abs() < 1e-12);
        // Sample 3 is (0°, 0.25), sample 4 (25°, 1): the same for both agents.
        assert!((at(3, 0, 0)[0] - (2.8 + 0.1)).abs() < 1e-12);
        assert!((at(3, 0, 1)[0] - (1.4 + 0.05)).abs() < 1e-12);
        let turn = |a: usize, base: Point| {
            let p = at(4, 0, a);
            (p[1] - base[1]).atan2(p[0] - base[0]).to_degrees()
        };
        assert!((turn(0, [2.8, 0.0]) - 25.0).abs() < 1e-9);
        assert!((turn(1, [1.4, 5.0]) - 25.0).abs() < 1e-9);
        // No randomness: another seed gives the same fan.
        assert_eq!(
            out,
            Fan::Fixed.predict(&obs(), 8, 2, 2, 20, &mut Rng::new(9))
        );
    }

    #[test]
    fn the_speed_fan_keeps_the_heading_and_a_constant_walker_keeps_its_speed() {
        let out = Fan::Speed.predict(&obs(), 8, 2, 3, 5, &mut Rng::new(3));
        for s in 0..5 {
            // Constant speeds: σ = 0, every sample is CV.
            assert!((out[(s * 3 + 2) * 2][0] - (2.8 + 1.2)).abs() < 1e-9);
            assert!((out[(s * 3 + 2) * 2 + 1][1] - 5.0).abs() < 1e-12);
        }
        let mut varying = obs();
        varying[6 * 2] = [2.0, 0.0]; // agent 0 speeds up then slows
        let out = Fan::Speed.predict(&varying, 8, 2, 1, 50, &mut Rng::new(3));
        let ends: Vec<f64> = (0..50).map(|s| out[s * 2][0]).collect();
        assert!(ends.iter().any(|x| (x - ends[0]).abs() > 1e-3), "spread");
        assert!(
            out.iter().step_by(2).all(|p| p[1].abs() < 1e-12),
            "heading kept"
        );
        assert_eq!("speed-fan".parse::<Fan>().ok(), Some(Fan::Speed));
    }
}
