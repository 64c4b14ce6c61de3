//! The conceptual neighbourhood diagram (CND), generated from the rules of spec §3.2–3.3.
//!
//! Nothing here is typed in: [`Cnd::new`] tests every ordered pair of states of a calculus with
//! [`are_neighbours`]. QTC_BC states are compared on the symbols both have (q1 q2 between a 2- and
//! a 4-symbol state), so `--00` and `--` are neighbours (they agree on q1 q2).

use super::calculus::Calculus;
use super::config::CndRule;
use super::state::QtcState;

/// Whether `t` is a conceptual neighbour of `s` under `rule` (spec §3.2). Symmetric.
///
/// Compares the first `min(s.n_symbols(), t.n_symbols())` symbols (the symbols both states have).
/// A state is not its own neighbour. R1 continuity: no compared symbol goes `+` ↔ `-`.
/// R2 dominance (only for [`CndRule::Dominance`]): the compared symbols do not mix a
/// non-zero → `0` change with a `0` → non-zero change.
pub fn are_neighbours(s: &QtcState, t: &QtcState, rule: CndRule) -> bool {
    if s == t {
        return false;
    }
    let mut to_zero = false;
    let mut from_zero = false;
    for (a, b) in s.symbols().iter().zip(t.symbols()) {
        match (a.is_zero(), b.is_zero()) {
            (false, false) if a != b => return false,
            (false, true) => to_zero = true,
            (true, false) => from_zero = true,
            _ => {}
        }
    }
    match rule {
        CndRule::Dominance => !(to_zero && from_zero),
        CndRule::Continuity => true,
    }
}

/// The CND of one calculus under one rule set: the sorted neighbour list of every state.
///
/// States are addressed by their dense index ([`Calculus::index`]); lists are sorted by index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cnd {
    calculus: Calculus,
    rule: CndRule,
    /// `neighbours[offsets[i] .. offsets[i + 1]]` are the neighbours of state `i` (CSR layout).
    offsets: Vec<u32>,
    neighbours: Vec<u16>,
}

impl Cnd {
    /// Generates the CND by testing every ordered pair of states (729² pairs for QTC_C2).
    pub fn new(calculus: Calculus, rule: CndRule) -> Self {
        let states: Vec<QtcState> = calculus.states().collect();
        let mut offsets = Vec::with_capacity(states.len() + 1);
        let mut neighbours = Vec::new();
        offsets.push(0u32);
        for s in &states {
            for (j, t) in states.iter().enumerate() {
                if are_neighbours(s, t, rule) {
                    // j < n_states() <= 729 fits in u16.
                    neighbours.push(j as u16);
                }
            }
            offsets.push(neighbours.len() as u32);
        }
        Cnd {
            calculus,
            rule,
            offsets,
            neighbours,
        }
    }

    /// The calculus.
    pub fn calculus(&self) -> Calculus {
        self.calculus
    }

    /// The rule set.
    pub fn rule(&self) -> CndRule {
        self.rule
    }

    /// Number of states (the calculus's [`Calculus::n_states`]).
    pub fn n_states(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Neighbour indices of state `index`, sorted; empty if `index` is out of range.
    pub fn neighbours(&self, index: u16) -> &[u16] {
        let i = usize::from(index);
        match (self.offsets.get(i), self.offsets.get(i + 1)) {
            (Some(&a), Some(&b)) => &self.neighbours[a as usize..b as usize],
            _ => &[],
        }
    }

    /// Number of neighbours N(s) of state `index` (0 if out of range).
    pub fn count(&self, index: u16) -> usize {
        self.neighbours(index).len()
    }

    /// alpha = 1/N(s) of state `index` (spec §3.1); 0 if out of range or without neighbours
    /// (no state of the four calculi lacks neighbours).
    pub fn alpha(&self, index: u16) -> f64 {
        match self.count(index) {
            0 => 0.0,
            n => 1.0 / n as f64,
        }
    }

    /// Whether `to` is a neighbour of `from`.
    pub fn is_transition(&self, from: u16, to: u16) -> bool {
        self.neighbours(from).binary_search(&to).is_ok()
    }

    /// Number of directed transitions (Σ N(s)).
    pub fn n_transitions(&self) -> usize {
        self.neighbours.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qtc::error::Result;

    fn closed_form(s: &QtcState, rule: CndRule) -> usize {
        let (n, z) = (s.n_nonzero() as u32, s.n_zero() as u32);
        match rule {
            CndRule::Dominance => (2usize.pow(n) - 1) + (3usize.pow(z) - 1),
            CndRule::Continuity => 2usize.pow(n) * 3usize.pow(z) - 1,
        }
    }

    fn count_of(cnd: &Cnd, state: &str) -> Result<usize> {
        Ok(cnd.count(cnd.calculus().parse_index(state)?))
    }

    #[test]
    fn counts_follow_closed_form_single_length_calculi() {
        for calculus in [Calculus::B, Calculus::C, Calculus::C2] {
            for rule in [CndRule::Dominance, CndRule::Continuity] {
                let cnd = Cnd::new(calculus, rule);
                for (i, s) in calculus.states().enumerate() {
                    assert_eq!(
                        cnd.count(i as u16),
                        closed_form(&s, rule),
                        "{calculus} {rule:?} {s}"
                    );
                }
            }
        }
    }

    #[test]
    fn cnd_is_symmetric_and_irreflexive() {
        for calculus in Calculus::ALL {
            for rule in [CndRule::Dominance, CndRule::Continuity] {
                let cnd = Cnd::new(calculus, rule);
                for i in 0..cnd.n_states() as u16 {
                    assert!(!cnd.is_transition(i, i));
                    for &j in cnd.neighbours(i) {
                        assert!(cnd.is_transition(j, i), "{calculus} {rule:?} {i} {j}");
                    }
                }
            }
        }
    }

    #[test]
    fn qtc_c_counts_match_spec() -> Result<()> {
        let cnd = Cnd::new(Calculus::C, CndRule::Dominance);
        assert_eq!(cnd.n_transitions(), 1088);
        for (state, n) in [
            ("----", 15),
            ("--0-", 9),
            ("+0-0", 11),
            ("-000", 27),
            ("0000", 80),
        ] {
            assert_eq!(count_of(&cnd, state)?, n, "{state}");
        }
        assert!((cnd.alpha(0) - 1.0 / 15.0).abs() < 1e-15);
        let cont = Cnd::new(Calculus::C, CndRule::Continuity);
        for (state, n) in [
            ("----", 15),
            ("--0-", 23),
            ("+0-0", 35),
            ("-000", 53),
            ("0000", 80),
        ] {
            assert_eq!(count_of(&cont, state)?, n, "{state}");
        }
        Ok(())
    }

    #[test]
    fn qtc_c_neighbours_of_all_minus_are_the_fifteen() -> Result<()> {
        // Dominance: only non-zero → 0 changes are possible from a fully non-zero state: the 15
        // non-empty subsets of the 4 symbols set to 0.
        let cnd = Cnd::new(Calculus::C, CndRule::Dominance);
        let names: Vec<String> = cnd
            .neighbours(0)
            .iter()
            .filter_map(|&j| Calculus::C.state(j).map(|s| s.to_string()))
            .collect();
        assert_eq!(names.len(), 15);
        assert!(
            names
                .iter()
                .all(|n| n.chars().all(|c| c == '-' || c == '0'))
        );
        assert!(names.contains(&"0000".to_string()) && !names.contains(&"----".to_string()));
        // §3.1: +--0 → +-0+ must pass through +--+ or +-00; both are neighbours of each end.
        let (a, b) = (
            Calculus::C.parse_index("+--0")?,
            Calculus::C.parse_index("+-0+")?,
        );
        assert!(!cnd.is_transition(a, b));
        for mid in ["+--+", "+-00"] {
            let m = Calculus::C.parse_index(mid)?;
            assert!(cnd.is_transition(a, m) && cnd.is_transition(m, b), "{mid}");
        }
        Ok(())
    }

    #[test]
    fn qtc_b_and_c2_counts_match_spec() -> Result<()> {
        let b = Cnd::new(Calculus::B, CndRule::Dominance);
        assert_eq!(b.n_transitions(), 32);
        for s in Calculus::B.states() {
            let want = if s.is_all_zero() { 8 } else { 3 };
            assert_eq!(b.count(Calculus::B.index(&s)?), want, "{s}");
        }
        let c2 = Cnd::new(Calculus::C2, CndRule::Dominance);
        assert_eq!(count_of(&c2, "------")?, 63);
        assert_eq!(count_of(&c2, "+-+-+-")?, 63);
        assert_eq!(count_of(&c2, "000000")?, 728);
        let c2c = Cnd::new(Calculus::C2, CndRule::Continuity);
        assert_eq!(count_of(&c2c, "000000")?, 728);
        assert_eq!(count_of(&c2c, "-00000")?, 2 * 243 - 1);
        Ok(())
    }

    #[test]
    fn bc_compares_common_symbols() -> Result<()> {
        // 4-symbol s = abcd: N_C(s) 4-symbol neighbours + (1 + N_B(ab)) 2-symbol ones
        // (the state ab itself agrees on q1 q2). 2-symbol s = ab: N_B(ab) 2-symbol neighbours
        // + 9·(1 + N_B(ab)) 4-symbol ones (any q3 q4 after an equal-or-neighbour prefix).
        let cnd = Cnd::new(Calculus::Bc, CndRule::Dominance);
        assert_eq!(count_of(&cnd, "----")?, 15 + 1 + 3);
        assert_eq!(count_of(&cnd, "0000")?, 80 + 1 + 8);
        assert_eq!(count_of(&cnd, "-000")?, 27 + 1 + 3);
        assert_eq!(count_of(&cnd, "00--")?, 11 + 1 + 8);
        assert_eq!(count_of(&cnd, "--")?, 3 + 9 * 4);
        assert_eq!(count_of(&cnd, "00")?, 8 + 81);
        let (c, b) = (
            Calculus::Bc.parse_index("--00")?,
            Calculus::Bc.parse_index("--")?,
        );
        assert!(cnd.is_transition(c, b) && cnd.is_transition(b, c));
        let far = Calculus::Bc.parse_index("++")?;
        assert!(!cnd.is_transition(c, far));
        Ok(())
    }

    #[test]
    fn out_of_range_index_has_no_neighbours() {
        let cnd = Cnd::new(Calculus::B, CndRule::Dominance);
        assert!(cnd.neighbours(9).is_empty());
        assert_eq!(cnd.alpha(9), 0.0);
    }
}
