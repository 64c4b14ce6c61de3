//! Sequence pipeline of a pair (spec §2.2, §2.5): raw per-step states, then the optional
//! `collapse` (merge consecutive equal states) and `validate` (insert one intermediate state
//! between consecutive non-neighbours), in that order.
//!
//! NeuroSyM weights always use the raw states; collapse and validate exist for sequence output
//! and QSRlib parity. `validate` always uses the R1 + R2 relation (QSRlib's), whatever the
//! configured `cnd_rule`, which only selects the alpha prior.

use super::cnd::are_neighbours;
use super::config::{CndRule, QtcConfig};
use super::error::{QtcError, Result};
use super::state::QtcState;
use super::step::{Point, Quantiser, StepState, check_finite};
use super::symbol::Symbol;

/// The state sequence of one pair.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct QtcSequence {
    /// The states: the N−1 raw states, or the result of collapse / validate when enabled.
    pub states: Vec<QtcState>,
    /// Indices in the **raw** sequence (step i = samples i → i+1) of the degenerate steps
    /// (k_prev == l_prev), whatever collapse / validate did to `states`.
    pub degenerate: Vec<usize>,
}

/// The N−1 raw states of two tracks of N samples at common time stamps (state i from sample i
/// to i+1). Fails on unequal lengths, fewer than 2 samples, non-finite coordinates or an invalid
/// configuration. Ignores `collapse` and `validate`.
pub fn raw_states(k: &[Point], l: &[Point], cfg: &QtcConfig) -> Result<Vec<StepState>> {
    let quantiser = Quantiser::new(cfg)?;
    if k.len() != l.len() {
        return Err(QtcError::LengthMismatch {
            k: k.len(),
            l: l.len(),
        });
    }
    if k.len() < 2 {
        return Err(QtcError::TooFewSamples { len: k.len() });
    }
    check_finite("k", k)?;
    check_finite("l", l)?;
    Ok(k.windows(2)
        .zip(l.windows(2))
        .map(|(k, l)| quantiser.step(k[0], k[1], l[0], l[1]))
        .collect())
}

/// Merges runs of equal consecutive states into one (a 2- and a 4-symbol QTC_BC state are never
/// equal, so they never merge).
pub fn collapse(states: &[QtcState]) -> Vec<QtcState> {
    let mut out: Vec<QtcState> = Vec::with_capacity(states.len());
    for s in states {
        if out.last() != Some(s) {
            out.push(*s);
        }
    }
    out
}

/// The state that `validate` inserts between `s` and `t`, or `None` when `t` equals `s` or is a
/// conceptual neighbour of it (R1 + R2, on the symbols both have).
///
/// Rule of spec §2.5: start from `t`; set to `0` every symbol that jumps `+` ↔ `-`; then, if some
/// symbol goes non-zero → `0` from `s` to that state, hold at `0` every symbol that goes
/// `0` → non-zero. Symbols that only `t` has are taken from `t`. Then `s → m` only sets symbols
/// to `0` (or only raises them) and `m → t` only raises symbols from `0`: both are transitions.
pub fn intermediate(s: &QtcState, t: &QtcState) -> Option<QtcState> {
    if s == t || are_neighbours(s, t, CndRule::Dominance) {
        return None;
    }
    let common = s.n_symbols().min(t.n_symbols());
    let mut m = *t;
    let mut lowers = false;
    for (i, &a) in s.symbols()[..common].iter().enumerate() {
        let b = t.symbol(i).unwrap_or(Symbol::Zero);
        if !a.is_zero() && !b.is_zero() && a != b {
            m = m.with_symbol(i, Symbol::Zero);
        }
        lowers |= !a.is_zero() && m.symbol(i).is_some_and(Symbol::is_zero);
    }
    if lowers {
        for (i, &a) in s.symbols()[..common].iter().enumerate() {
            if a.is_zero() {
                m = m.with_symbol(i, Symbol::Zero);
            }
        }
    }
    Some(m)
}

/// Inserts one [`intermediate`] state between every consecutive pair that is neither equal nor
/// a transition, so that the result is a sequence of equal or neighbouring states.
pub fn validate(states: &[QtcState]) -> Vec<QtcState> {
    let mut out = Vec::with_capacity(states.len() * 2);
    for (i, s) in states.iter().enumerate() {
        if let Some(prev) = i.checked_sub(1).and_then(|p| states.get(p))
            && let Some(m) = intermediate(prev, s)
        {
            out.push(m);
        }
        out.push(*s);
    }
    out
}

/// The pair's sequence as configured: raw states, then `collapse`, then `validate`.
/// `degenerate` holds raw step indices (see [`QtcSequence`]).
pub fn qtc_sequence(k: &[Point], l: &[Point], cfg: &QtcConfig) -> Result<QtcSequence> {
    let raw = raw_states(k, l, cfg)?;
    let degenerate = raw
        .iter()
        .enumerate()
        .filter(|(_, s)| s.degenerate)
        .map(|(i, _)| i)
        .collect();
    let mut states: Vec<QtcState> = raw.iter().map(|s| s.state).collect();
    if cfg.collapse {
        states = collapse(&states);
    }
    if cfg.validate {
        states = validate(&states);
    }
    Ok(QtcSequence { states, degenerate })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qtc::calculus::Calculus;

    fn parse(list: &[&str]) -> Result<Vec<QtcState>> {
        list.iter().map(|s| s.parse()).collect()
    }

    fn names(states: &[QtcState]) -> Vec<String> {
        states.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn validate_inserts_spec_examples() -> Result<()> {
        for (s, t, m) in [
            ("-0", "0-", "00"),
            ("--++", "-+++", "-0++"),
            ("+--0", "+-0+", "+-00"),
        ] {
            assert_eq!(names(&validate(&parse(&[s, t])?)), [s, m, t], "{s} -> {t}");
        }
        Ok(())
    }

    #[test]
    fn validate_keeps_transitions_and_repeats() -> Result<()> {
        let seq = parse(&["----", "-0--", "-0--", "0000", "+000"])?;
        assert_eq!(validate(&seq), seq);
        Ok(())
    }

    #[test]
    fn validate_bc_compares_common_symbols() -> Result<()> {
        // --00 → -- agrees on q1 q2: nothing inserted.
        assert_eq!(names(&validate(&parse(&["--00", "--"])?)), ["--00", "--"]);
        // --00 → ++ jumps on q1 q2: insert 00 (the target's length).
        assert_eq!(
            names(&validate(&parse(&["--00", "++"])?)),
            ["--00", "00", "++"]
        );
        // -+ → +-0+: zero q1 q2; q3 q4 come from the target.
        assert_eq!(
            names(&validate(&parse(&["-+", "+-0+"])?)),
            ["-+", "000+", "+-0+"]
        );
        Ok(())
    }

    #[test]
    fn collapse_merges_runs_before_validation() -> Result<()> {
        let seq = parse(&["-0", "-0", "0-", "0-", "0-", "--"])?;
        assert_eq!(names(&collapse(&seq)), ["-0", "0-", "--"]);
        assert_eq!(names(&validate(&collapse(&seq))), ["-0", "00", "0-", "--"]);
        // QTC_BC: 2- and 4-symbol states never merge.
        assert_eq!(collapse(&parse(&["00", "0000", "0000", "00"])?).len(), 3);
        Ok(())
    }

    /// splitmix64: a tiny deterministic generator, enough to draw test states.
    struct SplitMix(u64);

    impl SplitMix {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }

        fn below(&mut self, n: usize) -> u16 {
            (self.next() % n as u64) as u16
        }
    }

    #[test]
    fn validate_always_yields_neighbours_random_pairs() {
        let mut rng = SplitMix(0x5EED);
        for calculus in Calculus::ALL {
            let n = calculus.n_states();
            for _ in 0..20_000 {
                let seq: Vec<QtcState> = (0..4)
                    .filter_map(|_| calculus.state(rng.below(n)))
                    .collect();
                let out = validate(&seq);
                assert!(out.len() < 2 * seq.len());
                for w in out.windows(2) {
                    assert!(
                        w[0] == w[1] || are_neighbours(&w[0], &w[1], CndRule::Dominance),
                        "{calculus}: {seq:?} -> {}",
                        names(&out).join(" ")
                    );
                }
                // Every inserted state belongs to the calculus.
                assert!(out.iter().all(|s| calculus.index(s).is_ok()));
            }
        }
    }

    #[test]
    fn sequence_reports_raw_degenerate_indices() -> Result<()> {
        // k static at (0,0); l passes through k's position: (2,0) (1,0) (0,0) (-1,0) (-1,0).
        let k = [[0., 0.]; 5];
        let l = [[2., 0.], [1., 0.], [0., 0.], [-1., 0.], [-1., 0.]];
        let raw = qtc_sequence(&k, &l, &QtcConfig::default())?;
        // Steps: 0: l towards k (q2 '-'); 1: towards ('-'); 2: l_prev = k_prev → degenerate;
        // 3: both static → 0000.
        assert_eq!(names(&raw.states), ["0-00", "0-00", "0000", "0000"]);
        assert_eq!(raw.degenerate, [2]);
        let cfg = QtcConfig {
            collapse: true,
            validate: true,
            ..QtcConfig::default()
        };
        let seq = qtc_sequence(&k, &l, &cfg)?;
        assert_eq!(names(&seq.states), ["0-00", "0000"]);
        assert_eq!(seq.degenerate, [2]);
        Ok(())
    }

    #[test]
    fn raw_states_rejects_bad_tracks() {
        let c = QtcConfig::default();
        assert_eq!(
            raw_states(&[[0., 0.], [1., 0.]], &[[0., 0.]], &c),
            Err(QtcError::LengthMismatch { k: 2, l: 1 })
        );
        assert_eq!(
            raw_states(&[[0., 0.]], &[[1., 0.]], &c),
            Err(QtcError::TooFewSamples { len: 1 })
        );
        assert!(matches!(
            raw_states(&[[0., 0.], [1., 0.]], &[[0., 0.], [f64::INFINITY, 0.]], &c),
            Err(QtcError::NonFinite { index: 1, .. })
        ));
    }
}
