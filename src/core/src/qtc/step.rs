//! The closed-form QTC state of one step (spec §2.2, §2.3): the double cross of the earlier
//! positions, the later positions tested against it, strict comparisons against q.
//!
//! [`Quantiser`] is the single implementation used by the pairwise functions and by the dense
//! scene labeller, so both give bit-identical states.

use super::calculus::{BC_B_OFFSET, Calculus};
use super::config::{Q12Rule, QtcConfig};
use super::error::{QtcError, Result};
use super::state::QtcState;

/// A 2-D point or vector in metres.
pub type Point = [f64; 2];

/// The state of one step (samples i → i+1) and whether it is degenerate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct StepState {
    /// The state (all `0` when degenerate).
    pub state: QtcState,
    /// `true` when k_prev == l_prev: the line k→l is undefined and the state is all `0`.
    pub degenerate: bool,
}

/// Base-3 code of the all-`0` state with `n` symbols: Σ 3^i, i < n.
const fn zero_code(n: u32) -> u16 {
    let mut code = 0u16;
    let mut i = 0;
    while i < n {
        code = code * 3 + 1;
        i += 1;
    }
    code
}

#[inline(always)]
fn sub(a: Point, b: Point) -> Point {
    [a[0] - b[0], a[1] - b[1]]
}

#[inline(always)]
fn dot(a: Point, b: Point) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

#[inline(always)]
fn cross(a: Point, b: Point) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

#[inline(always)]
fn norm(a: Point) -> f64 {
    dot(a, a).sqrt()
}

/// Absolute angle between two vectors, in [0, π].
#[inline(always)]
fn angle(a: Point, b: Point) -> f64 {
    cross(a, b).abs().atan2(dot(a, b))
}

/// Precomputed configuration of the closed form: computes dense state indices
/// ([`Calculus::index`]) from four positions in a few flops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantiser {
    calculus: Calculus,
    q: f64,
    q_theta: f64,
    bc_distance: f64,
    q12: Q12Rule,
}

impl Quantiser {
    /// Checks `cfg` ([`QtcConfig::validate`]) and keeps what the closed form needs.
    pub fn new(cfg: &QtcConfig) -> Result<Self> {
        cfg.validate()?;
        Ok(Quantiser {
            calculus: cfg.calculus,
            q: cfg.threshold,
            q_theta: cfg.angle_threshold,
            bc_distance: cfg.bc_distance,
            q12: cfg.q12_rule,
        })
    }

    /// The calculus whose indices [`Quantiser::index`] returns.
    pub fn calculus(&self) -> Calculus {
        self.calculus
    }

    /// Base-3 digit of `sym(x / |d|)` given `qn = q·|d|`: `-` (0) if x > qn, `+` (2) if
    /// x < −qn, else `0` (1). Multiplying the threshold instead of dividing the numerator is the
    /// same comparison for |d| > 0, costs no division, and at q = 0 is exactly the sign of x.
    #[inline(always)]
    fn digit(x: f64, qn: f64) -> u16 {
        1 + u16::from(x < -qn) - u16::from(x > qn)
    }

    /// Dense state index of the step (k_prev → k_now, l_prev → l_now) and the degenerate flag.
    ///
    /// Positions must be finite (not checked here: this is the hot path). Swapping k and l
    /// gives exactly the swapped state ([`QtcState::swapped`]): every quantity is computed so
    /// that the swapped pair evaluates the same floating-point operations on negated operands
    /// (`l − k` is exactly `−(k − l)`).
    #[inline(always)]
    pub fn index(&self, k_prev: Point, k_now: Point, l_prev: Point, l_now: Point) -> (u16, bool) {
        let d = sub(l_prev, k_prev);
        let dd = dot(d, d);
        // QTC_BC picks its length from the *now* distance, degenerate or not.
        let close = match self.calculus {
            Calculus::Bc => norm(sub(l_now, k_now)) <= self.bc_distance,
            _ => true,
        };
        if dd == 0.0 {
            // k_prev == l_prev (or |d|² underflows): the line k→l is undefined.
            let index = match (self.calculus, close) {
                (Calculus::B, _) => zero_code(2),
                (Calculus::C, _) => zero_code(4),
                (Calculus::C2, _) => zero_code(6),
                (Calculus::Bc, true) => zero_code(4),
                (Calculus::Bc, false) => BC_B_OFFSET + zero_code(2),
            };
            return (index, true);
        }
        // q·|d|; at q = 0 no square root is needed.
        let qn = if self.q == 0.0 {
            0.0
        } else {
            self.q * dd.sqrt()
        };
        let mk = sub(k_now, k_prev);
        let ml = sub(l_now, l_prev);
        let nd = [-d[0], -d[1]];
        let (q1, q2) = match self.q12 {
            Q12Rule::Projection => (Self::digit(dot(mk, d), qn), Self::digit(dot(ml, nd), qn)),
            Q12Rule::Distance => {
                let dn = dd.sqrt();
                (
                    Self::digit(dn - norm(sub(k_now, l_prev)), self.q),
                    Self::digit(dn - norm(sub(l_now, k_prev)), self.q),
                )
            }
        };
        let b = q1 * 3 + q2;
        if self.calculus == Calculus::B || !close {
            let offset = if self.calculus == Calculus::Bc {
                BC_B_OFFSET
            } else {
                0
            };
            return (offset + b, false);
        }
        let q3 = Self::digit(cross(d, mk), qn);
        let q4 = Self::digit(cross(nd, ml), qn);
        let c = (b * 3 + q3) * 3 + q4;
        if self.calculus != Calculus::C2 {
            return (c, false);
        }
        let (vk, vl) = (norm(mk), norm(ml));
        let q5 = Self::comparison_digit(vk, vl, self.q);
        // Project convention: the angle of a (near-)stationary agent is undefined → q6 = 0.
        let q6 = if vk <= self.q || vl <= self.q {
            1
        } else {
            Self::comparison_digit(angle(mk, d), angle(ml, nd), self.q_theta)
        };
        ((c * 3 + q5) * 3 + q6, false)
    }

    /// Base-3 digit of the comparison of `a` with `b`: `-` if a − b < −q, `+` if a − b > q.
    /// Written on the difference so that swapping `a` and `b` negates the symbol exactly
    /// (`b − a` is exactly `−(a − b)` in floating point).
    #[inline(always)]
    fn comparison_digit(a: f64, b: f64, q: f64) -> u16 {
        let x = a - b;
        1 + u16::from(x > q) - u16::from(x < -q)
    }

    /// The step's state and degenerate flag as values.
    pub fn step(&self, k_prev: Point, k_now: Point, l_prev: Point, l_now: Point) -> StepState {
        let (index, degenerate) = self.index(k_prev, k_now, l_prev, l_now);
        // Every index the closed form builds is in range for its calculus.
        let state = self
            .calculus
            .state(index)
            .expect("Quantiser::index returned an out-of-range index; this is a bug");
        StepState { state, degenerate }
    }
}

/// Checks that every coordinate of `points` is finite.
pub(crate) fn check_finite(track: &str, points: &[Point]) -> Result<()> {
    match points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        Some(index) => Err(QtcError::NonFinite {
            track: track.to_owned(),
            index,
        }),
        None => Ok(()),
    }
}

/// The state of one step of the pair (k, l): `k = [k_prev, k_now]`, `l = [l_prev, l_now]`.
///
/// Fails on an invalid configuration or a non-finite coordinate.
pub fn step_state(k: [Point; 2], l: [Point; 2], cfg: &QtcConfig) -> Result<StepState> {
    let quantiser = Quantiser::new(cfg)?;
    check_finite("k", &k)?;
    check_finite("l", &l)?;
    Ok(quantiser.step(k[0], k[1], l[0], l[1]))
}

#[cfg(test)]
#[path = "step_tests.rs"]
mod tests;
