//! Resampling a timestamped history (any rate, possibly irregular) to a model's fixed step.
//!
//! The model observes `n` points on the grid `g_i = end − (n − 1 − i)·dt`, i = 0..n−1, where `end`
//! is the snapshot's stamp, so that every agent of a scene is sampled at the same instants.
//! - Grid times inside `[t_first, t_last]`: linear interpolation between the neighbouring samples.
//! - Grid times after `t_last` (the newest observation is older than the stamp): constant-velocity
//!   forward extrapolation, allowed up to [`ResamplePolicy::max_staleness`] seconds; older is an error.
//! - Grid times before `t_first` (a **short history**, covering less than `(n − 1)·dt`): by
//!   [`ShortHistory`], constant-velocity back-extrapolation (default) or edge replication; a
//!   single-point history has zero velocity, so both policies replicate it. The [`ResampleReport`]
//!   counts what was done so that callers can warn.
//!
//! Velocities for extrapolation are taken over the first (last) `h = min(dt, span)` seconds of the
//! history, on the interpolated track, so dense noisy input does not produce a jittery velocity.

use crate::error::HistoryError;
use crate::track::{Point, StampedPoint};

/// What to do with grid points before the oldest observation.
///
/// With the `clap` feature it is a `clap::ValueEnum`: `constant-velocity` (alias
/// `constant_velocity`, the serde name) or `replicate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum ShortHistory {
    /// Extrapolate backwards at the velocity of the oldest `dt` seconds of the history.
    #[default]
    #[cfg_attr(feature = "clap", value(alias = "constant_velocity"))]
    ConstantVelocity,
    /// Repeat the oldest observation.
    Replicate,
}

/// Tolerances and the short-history policy.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ResamplePolicy {
    /// How old (seconds before `end`) the newest observation may be; beyond, the history is stale.
    pub max_staleness: f64,
    /// How far (seconds) the newest observation may lie after `end` (clock skew) before it is refused.
    pub future_tolerance: f64,
    /// Policy for histories shorter than the model's observation window.
    pub short_history: ShortHistory,
}

impl Default for ResamplePolicy {
    fn default() -> Self {
        Self {
            max_staleness: 1.0,
            future_tolerance: 0.05,
            short_history: ShortHistory::ConstantVelocity,
        }
    }
}

/// What resampling did to one history.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct ResampleReport {
    /// Grid points inside the observed time span (interpolated).
    pub interpolated: usize,
    /// Grid points before the oldest observation (short history).
    pub back_extrapolated: usize,
    /// Grid points after the newest observation (stale tail).
    pub forward_extrapolated: usize,
    /// The history had exactly one point.
    pub single_point: bool,
}

impl ResampleReport {
    /// True when part of the window had to be invented before the oldest observation.
    pub fn is_short(&self) -> bool {
        self.back_extrapolated > 0
    }
}

/// Checks a history: non-empty, finite, strictly increasing time stamps.
pub fn validate_history(history: &[StampedPoint]) -> Result<(), HistoryError> {
    if history.is_empty() {
        return Err(HistoryError::Empty);
    }
    for (index, p) in history.iter().enumerate() {
        for (field, value) in [("t", p.t), ("x", p.x), ("y", p.y)] {
            if !value.is_finite() {
                return Err(HistoryError::NonFinite {
                    index,
                    field,
                    value,
                });
            }
        }
        if index > 0 {
            let previous = history[index - 1].t;
            if p.t == previous {
                return Err(HistoryError::DuplicateTime { index, t: p.t });
            }
            if p.t < previous {
                return Err(HistoryError::Unsorted {
                    index,
                    t: p.t,
                    previous,
                });
            }
        }
    }
    Ok(())
}

/// Position at time `t` inside `[t_first, t_last]` by linear interpolation.
fn interpolate(h: &[StampedPoint], t: f64) -> Point {
    // First index with time >= t.
    let i = h.partition_point(|p| p.t < t);
    if i == 0 {
        return h[0].point();
    }
    if i >= h.len() {
        return h[h.len() - 1].point();
    }
    if h[i].t == t {
        // On an observation: its own point, not `a + 1.0 * (b - a)` (which may be 1 ULP off).
        return h[i].point();
    }
    let (a, b) = (h[i - 1], h[i]);
    let w = (t - a.t) / (b.t - a.t);
    [a.x + w * (b.x - a.x), a.y + w * (b.y - a.y)]
}

/// Resamples `history` to `n` points at step `dt` ending at `end` (seconds).
///
/// `dt` must be positive and `n >= 1`; the history is validated first ([`validate_history`]).
pub fn resample(
    history: &[StampedPoint],
    end: f64,
    dt: f64,
    n: usize,
    policy: &ResamplePolicy,
) -> Result<(Vec<Point>, ResampleReport), HistoryError> {
    validate_history(history)?;
    let (first, last) = (history[0], history[history.len() - 1]);
    if last.t > end + policy.future_tolerance {
        return Err(HistoryError::FromTheFuture {
            newest: last.t,
            stamp: end,
        });
    }
    if end - last.t > policy.max_staleness {
        return Err(HistoryError::Stale {
            newest: last.t,
            age: end - last.t,
            limit: policy.max_staleness,
        });
    }
    let span = last.t - first.t;
    let h = dt.min(span);
    let velocity = |from: f64, to: f64| -> Point {
        if h <= 0.0 {
            return [0.0, 0.0];
        }
        let (a, b) = (interpolate(history, from), interpolate(history, to));
        [(b[0] - a[0]) / h, (b[1] - a[1]) / h]
    };
    let v_start = velocity(first.t, first.t + h);
    let v_end = velocity(last.t - h, last.t);
    let mut report = ResampleReport {
        single_point: history.len() == 1,
        ..ResampleReport::default()
    };
    let mut points = Vec::with_capacity(n);
    // Grid times within EPS of an end of the history count as inside it (0.4 * 7 != 2.8 in f64).
    const EPS: f64 = 1e-9;
    for i in 0..n {
        let g = end - (n - 1 - i) as f64 * dt;
        let p = if g < first.t - EPS {
            report.back_extrapolated += 1;
            match policy.short_history {
                ShortHistory::ConstantVelocity => {
                    let d = g - first.t;
                    [first.x + d * v_start[0], first.y + d * v_start[1]]
                }
                ShortHistory::Replicate => first.point(),
            }
        } else if g > last.t + EPS {
            report.forward_extrapolated += 1;
            let d = g - last.t;
            [last.x + d * v_end[0], last.y + d * v_end[1]]
        } else {
            report.interpolated += 1;
            interpolate(history, g)
        };
        points.push(p);
    }
    Ok((points, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sp(t: f64, x: f64, y: f64) -> StampedPoint {
        StampedPoint::new(t, x, y)
    }

    fn close(a: &[Point], b: &[Point]) -> bool {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(p, q)| (p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9)
    }

    #[test]
    fn on_grid_history_is_unchanged() -> Result<(), HistoryError> {
        let h: Vec<_> = (0..8)
            .map(|i| sp(i as f64 * 0.4, i as f64, 2.0 * i as f64))
            .collect();
        let (pts, rep) = resample(&h, 2.8, 0.4, 8, &ResamplePolicy::default())?;
        let want: Vec<Point> = (0..8).map(|i| [i as f64, 2.0 * i as f64]).collect();
        assert!(close(&pts, &want), "{pts:?}");
        assert_eq!(
            rep,
            ResampleReport {
                interpolated: 8,
                ..ResampleReport::default()
            }
        );
        Ok(())
    }

    #[test]
    fn points_on_the_grid_pass_through_bit_for_bit() -> Result<(), HistoryError> {
        // Grid times as the resampler computes them; positions where `a + (b - a) != b`.
        let (end, dt) = (13.6, 0.4);
        let xs = [13.4487205051, 1e-3, 0.1, 1e-5, 7.77777777, 1e-7, 3.3, 1e-9];
        let h: Vec<_> = (0..8)
            .map(|i| sp(end - (7 - i) as f64 * dt, xs[i], xs[7 - i]))
            .collect();
        let (pts, _) = resample(&h, end, dt, 8, &ResamplePolicy::default())?;
        let want: Vec<Point> = h.iter().map(StampedPoint::point).collect();
        assert_eq!(pts, want);
        Ok(())
    }

    #[test]
    fn irregular_10hz_history_is_interpolated() -> Result<(), HistoryError> {
        // x = t (1 m/s), sampled at irregular times; the 0.4 s grid lands between samples.
        let ts = [0.0, 0.13, 0.2, 0.35, 0.5, 0.61, 0.8, 0.95, 1.2];
        let h: Vec<_> = ts.iter().map(|&t| sp(t, t, -t)).collect();
        let (pts, rep) = resample(&h, 1.2, 0.4, 4, &ResamplePolicy::default())?;
        assert!(
            close(&pts, &[[0.0, 0.0], [0.4, -0.4], [0.8, -0.8], [1.2, -1.2]]),
            "{pts:?}"
        );
        assert!(!rep.is_short());
        Ok(())
    }

    #[test]
    fn short_history_is_back_extrapolated_at_constant_velocity() -> Result<(), HistoryError> {
        // Two points 0.4 s apart moving +1 m per step; the model wants 4 points.
        let h = [sp(10.0, 5.0, 0.0), sp(10.4, 6.0, 0.0)];
        let (pts, rep) = resample(&h, 10.4, 0.4, 4, &ResamplePolicy::default())?;
        assert!(
            close(&pts, &[[3.0, 0.0], [4.0, 0.0], [5.0, 0.0], [6.0, 0.0]]),
            "{pts:?}"
        );
        assert_eq!((rep.back_extrapolated, rep.interpolated), (2, 2));
        let replicate = ResamplePolicy {
            short_history: ShortHistory::Replicate,
            ..ResamplePolicy::default()
        };
        let (pts, _) = resample(&h, 10.4, 0.4, 4, &replicate)?;
        assert!(
            close(&pts, &[[5.0, 0.0], [5.0, 0.0], [5.0, 0.0], [6.0, 0.0]]),
            "{pts:?}"
        );
        Ok(())
    }

    #[test]
    fn single_point_is_replicated() -> Result<(), HistoryError> {
        let (pts, rep) = resample(
            &[sp(3.0, 1.0, 2.0)],
            3.0,
            0.4,
            3,
            &ResamplePolicy::default(),
        )?;
        assert!(close(&pts, &[[1.0, 2.0]; 3]));
        assert!(rep.single_point && rep.is_short());
        Ok(())
    }

    #[test]
    fn stale_tail_is_extrapolated_forward_within_the_limit() -> Result<(), HistoryError> {
        let h = [sp(0.0, 0.0, 0.0), sp(0.4, 0.4, 0.0), sp(0.8, 0.8, 0.0)];
        let (pts, rep) = resample(&h, 1.0, 0.4, 3, &ResamplePolicy::default())?;
        assert!(
            close(&pts, &[[0.2, 0.0], [0.6, 0.0], [1.0, 0.0]]),
            "{pts:?}"
        );
        assert_eq!(rep.forward_extrapolated, 1);
        let err = resample(&h, 5.0, 0.4, 3, &ResamplePolicy::default()).expect_err("stale");
        assert!(matches!(err, HistoryError::Stale { .. }));
        let err = resample(&h, 0.5, 0.4, 3, &ResamplePolicy::default()).expect_err("future");
        assert!(matches!(err, HistoryError::FromTheFuture { .. }));
        Ok(())
    }

    #[test]
    fn malformed_histories_are_refused_with_the_index() {
        let p = ResamplePolicy::default();
        assert_eq!(resample(&[], 0.0, 0.4, 8, &p), Err(HistoryError::Empty));
        let e = resample(
            &[sp(0.0, 0.0, 0.0), sp(0.4, f64::NAN, 0.0)],
            0.4,
            0.4,
            2,
            &p,
        )
        .expect_err("nan");
        assert!(
            matches!(
                e,
                HistoryError::NonFinite {
                    index: 1,
                    field: "x",
                    ..
                }
            ),
            "{e:?}"
        );
        let e = resample(&[sp(0.4, 0.0, 0.0), sp(0.0, 0.0, 0.0)], 0.4, 0.4, 2, &p)
            .expect_err("unsorted");
        assert!(
            matches!(e, HistoryError::Unsorted { index: 1, .. }),
            "{e:?}"
        );
        let e =
            resample(&[sp(0.4, 0.0, 0.0), sp(0.4, 1.0, 0.0)], 0.4, 0.4, 2, &p).expect_err("dup");
        assert!(
            matches!(e, HistoryError::DuplicateTime { index: 1, .. }),
            "{e:?}"
        );
        assert!(e.to_string().contains("points 0 and 1"), "{e}");
    }
}
