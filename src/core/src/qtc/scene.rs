//! Dense pairwise labelling of a scene window (spec §3.6, §5.1): for every ordered pair (i, j)
//! of P agents over T frames, the raw per-step states and the alpha weights per frame.
//!
//! Row r = i·P + j (i major, k = i the ego, l = j). Weights are (P·P, T) row-major; states and
//! flags are (P·P, T−1), state s being the step s → s+1. Weight at frame f ≥ 1 is the alpha of
//! step f−1 → f; frame 0 is 0 for neighbours; the self pair is 1 at every frame; a step without
//! a state (an agent absent at f−1 or f) has weight 0.

use super::alpha::AlphaTable;
use super::calculus::Calculus;
use super::config::QtcConfig;
use super::error::{QtcError, Result};
use super::step::{Point, Quantiser};

/// State code stored for a step without a state ([`StepFlag::Missing`]).
pub const NO_STATE: u16 = u16::MAX;

/// What a state slot holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum StepFlag {
    /// No state: one of the agents is absent at one of the two frames; the code is [`NO_STATE`].
    #[default]
    Missing = 0,
    /// An ordinary state.
    Valid = 1,
    /// k_prev == l_prev: the all-`0` state, flagged (always the case for the self pair).
    Degenerate = 2,
}

/// The labels of one scene window; reusable across calls (buffers keep their capacity).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SceneLabels {
    calculus: Calculus,
    p: usize,
    t: usize,
    weights: Vec<f32>,
    states: Vec<u16>,
    flags: Vec<StepFlag>,
}

impl SceneLabels {
    /// Empty labels (P = T = 0); fill them with [`SceneLabeller::label_into`].
    pub fn new() -> Self {
        SceneLabels::default()
    }

    /// The calculus that decodes [`SceneLabels::states`] ([`Calculus::state`]).
    pub fn calculus(&self) -> Calculus {
        self.calculus
    }

    /// Number of agents P.
    pub fn p(&self) -> usize {
        self.p
    }

    /// Number of frames T.
    pub fn t(&self) -> usize {
        self.t
    }

    /// Row of the ordered pair (i, j): `i * P + j`.
    pub fn row(&self, i: usize, j: usize) -> usize {
        i * self.p + j
    }

    /// Weights, (P·P, T) row-major.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// Dense state indices, (P·P, T−1) row-major; [`NO_STATE`] where the flag is `Missing`.
    pub fn states(&self) -> &[u16] {
        &self.states
    }

    /// Flags, (P·P, T−1) row-major.
    pub fn flags(&self) -> &[StepFlag] {
        &self.flags
    }

    /// Weight of pair (i, j) at `frame`, if in range.
    pub fn weight(&self, i: usize, j: usize, frame: usize) -> Option<f32> {
        if i >= self.p || j >= self.p || frame >= self.t {
            return None;
        }
        self.weights.get(self.row(i, j) * self.t + frame).copied()
    }

    /// State index and flag of pair (i, j) at `step` (frames step → step+1), if in range.
    pub fn state(&self, i: usize, j: usize, step: usize) -> Option<(u16, StepFlag)> {
        let steps = self.t.saturating_sub(1);
        if i >= self.p || j >= self.p || step >= steps {
            return None;
        }
        let at = self.row(i, j) * steps + step;
        Some((*self.states.get(at)?, *self.flags.get(at)?))
    }

    /// Sizes the buffers for (p, t) without shrinking their capacity.
    fn reset(&mut self, calculus: Calculus, p: usize, t: usize) -> Result<()> {
        let rows = p.checked_mul(p).ok_or(QtcError::SceneTooLarge { p, t })?;
        let n_weights = rows
            .checked_mul(t)
            .ok_or(QtcError::SceneTooLarge { p, t })?;
        let n_states = rows * t.saturating_sub(1);
        self.calculus = calculus;
        self.p = p;
        self.t = t;
        // Every slot is overwritten by the labeller, so old values may stay.
        self.weights.resize(n_weights, 0.0);
        self.states.resize(n_states, NO_STATE);
        self.flags.resize(n_states, StepFlag::Missing);
        Ok(())
    }
}

/// Labels scenes for one configuration: the closed form plus the precomputed alpha table.
///
/// Build it once (generating the CND costs up to a few ms for QTC_C2) and share it; labelling
/// is then a few flops and one table load per pair-step.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneLabeller {
    quantiser: Quantiser,
    alpha: AlphaTable,
    /// `swap[index(s)] = index(s.swapped())`: the state of (j, i) from that of (i, j).
    swap: Vec<u16>,
}

impl SceneLabeller {
    /// Validates `cfg` and generates the alpha table of `(cfg.calculus, cfg.cnd_rule)`.
    pub fn new(cfg: &QtcConfig) -> Result<Self> {
        let calculus = cfg.calculus;
        let swap = calculus
            .states()
            .map(|s| calculus.index(&s.swapped()))
            .collect::<Result<Vec<u16>>>()?;
        Ok(SceneLabeller {
            quantiser: Quantiser::new(cfg)?,
            alpha: AlphaTable::new(calculus, cfg.cnd_rule),
            swap,
        })
    }

    /// The calculus of the states produced.
    pub fn calculus(&self) -> Calculus {
        self.quantiser.calculus()
    }

    /// The alpha table used for the weights.
    pub fn alpha_table(&self) -> &AlphaTable {
        &self.alpha
    }

    /// Labels a scene into new buffers. `positions` and `present` are time-major (index
    /// `frame * p + agent`, length P·T); `present = None` means every agent is present at every
    /// frame. Coordinates of absent agents are ignored; those of present agents must be finite.
    pub fn label(
        &self,
        positions: &[Point],
        present: Option<&[bool]>,
        p: usize,
        t: usize,
    ) -> Result<SceneLabels> {
        let mut out = SceneLabels::new();
        self.label_into(positions, present, p, t, &mut out)?;
        Ok(out)
    }

    /// Like [`SceneLabeller::label`], writing into `out` (no allocation once `out` has grown to
    /// the largest scene size).
    pub fn label_into(
        &self,
        positions: &[Point],
        present: Option<&[bool]>,
        p: usize,
        t: usize,
        out: &mut SceneLabels,
    ) -> Result<()> {
        check_scene(positions, present, p, t)?;
        out.reset(self.calculus(), p, t)?;
        let steps = t.saturating_sub(1);
        let alpha = self.alpha.as_slice();
        let SceneLabels {
            weights,
            states,
            flags,
            ..
        } = out;
        self.for_each_step(positions, present, p, t, |row, step, result| {
            let at = row * steps + step;
            let (w, code, flag) = match result {
                Some((code, false)) => (alpha_of(alpha, code), code, StepFlag::Valid),
                Some((code, true)) => (alpha_of(alpha, code), code, StepFlag::Degenerate),
                None => (0.0, NO_STATE, StepFlag::Missing),
            };
            weights[row * t + step + 1] = w;
            states[at] = code;
            flags[at] = flag;
        });
        fix_first_frame_and_self(weights, p, t);
        Ok(())
    }

    /// Weights only, into a caller buffer of length P·P·T: the server hot path.
    pub fn weights_into(
        &self,
        positions: &[Point],
        present: Option<&[bool]>,
        p: usize,
        t: usize,
        weights: &mut [f32],
    ) -> Result<()> {
        check_scene(positions, present, p, t)?;
        let expected = p
            .checked_mul(p)
            .and_then(|r| r.checked_mul(t))
            .ok_or(QtcError::SceneTooLarge { p, t })?;
        if weights.len() != expected {
            return Err(QtcError::SceneShape {
                what: "weights",
                expected,
                found: weights.len(),
            });
        }
        let alpha = self.alpha.as_slice();
        self.for_each_step(positions, present, p, t, |row, step, result| {
            weights[row * t + step + 1] = result.map_or(0.0, |(code, _)| alpha_of(alpha, code));
        });
        fix_first_frame_and_self(weights, p, t);
        Ok(())
    }

    /// Calls `emit(row, step, state)` for every row (self pairs included) and step, with
    /// `None` where an agent is absent at either frame of the step.
    ///
    /// Only pairs i < j run the closed form; (j, i) is its swapped state, which is bit-identical
    /// to computing it directly (every symbol of the closed form is exactly antisymmetric under
    /// k ↔ l, see [`Quantiser::index`]); the pairwise-agreement tests check this.
    #[inline(always)]
    fn for_each_step<F>(
        &self,
        pos: &[Point],
        present: Option<&[bool]>,
        p: usize,
        t: usize,
        mut emit: F,
    ) where
        F: FnMut(usize, usize, Option<(u16, bool)>),
    {
        let q = &self.quantiser;
        let swap = self.swap.as_slice();
        for f in 1..t {
            let step = f - 1;
            let (prev, now) = (&pos[step * p..f * p], &pos[f * p..(f + 1) * p]);
            let both = |a: usize| present.is_none_or(|m| m[step * p + a] && m[f * p + a]);
            for i in 0..p {
                let (kp, kn, ok_i) = (prev[i], now[i], both(i));
                emit(i * p + i, step, ok_i.then(|| q.index(kp, kn, kp, kn)));
                for j in i + 1..p {
                    if ok_i && both(j) {
                        let (code, degenerate) = q.index(kp, kn, prev[j], now[j]);
                        let swapped = swap.get(usize::from(code)).copied().unwrap_or(NO_STATE);
                        emit(i * p + j, step, Some((code, degenerate)));
                        emit(j * p + i, step, Some((swapped, degenerate)));
                    } else {
                        emit(i * p + j, step, None);
                        emit(j * p + i, step, None);
                    }
                }
            }
        }
    }
}

/// alpha of a state index produced by the quantiser (always in range for its calculus).
#[inline(always)]
fn alpha_of(alpha: &[f32], code: u16) -> f32 {
    alpha.get(usize::from(code)).copied().unwrap_or(0.0)
}

/// Frame 0 is 0 for every pair, then the self rows are 1 at every frame.
fn fix_first_frame_and_self(weights: &mut [f32], p: usize, t: usize) {
    if t == 0 {
        return;
    }
    for row in weights.chunks_exact_mut(t) {
        row[0] = 0.0;
    }
    for i in 0..p {
        let r = i * p + i;
        weights[r * t..(r + 1) * t].fill(1.0);
    }
}

/// Checks buffer lengths and that present agents have finite coordinates.
fn check_scene(positions: &[Point], present: Option<&[bool]>, p: usize, t: usize) -> Result<()> {
    let expected = p.checked_mul(t).ok_or(QtcError::SceneTooLarge { p, t })?;
    if positions.len() != expected {
        return Err(QtcError::SceneShape {
            what: "positions",
            expected,
            found: positions.len(),
        });
    }
    if let Some(m) = present
        && m.len() != expected
    {
        return Err(QtcError::SceneShape {
            what: "present",
            expected,
            found: m.len(),
        });
    }
    for (idx, xy) in positions.iter().enumerate() {
        let here = present.is_none_or(|m| m[idx]);
        if here && !(xy[0].is_finite() && xy[1].is_finite()) {
            return Err(QtcError::NonFinite {
                track: format!("agent {}", idx % p),
                index: idx / p,
            });
        }
    }
    Ok(())
}

/// One-off convenience: builds a [`SceneLabeller`] for `cfg` and labels one scene. Prefer a
/// long-lived labeller when labelling many scenes (it generates the CND once).
pub fn label_scene(
    positions: &[Point],
    present: Option<&[bool]>,
    p: usize,
    t: usize,
    cfg: &QtcConfig,
) -> Result<SceneLabels> {
    SceneLabeller::new(cfg)?.label(positions, present, p, t)
}

#[cfg(test)]
#[path = "scene_tests.rs"]
mod tests;
