//! `AlphaTable`: alpha = 1/N(s) for every state of a calculus, indexed by dense state index.
//!
//! Built once from the generated [`Cnd`]; a lookup is one bounds-checked load, so the scene
//! labeller spends its time on geometry, not on the prior.

use super::calculus::Calculus;
use super::cnd::Cnd;
use super::config::CndRule;

/// alpha per state (`f32`, the dtype the models consume), indexed by [`Calculus::index`].
#[derive(Debug, Clone, PartialEq)]
pub struct AlphaTable {
    calculus: Calculus,
    rule: CndRule,
    alpha: Vec<f32>,
}

impl AlphaTable {
    /// Generates the CND of `calculus` under `rule` and keeps 1/N(s) for every state.
    pub fn new(calculus: Calculus, rule: CndRule) -> Self {
        AlphaTable::from_cnd(&Cnd::new(calculus, rule))
    }

    /// The table of an already generated CND.
    pub fn from_cnd(cnd: &Cnd) -> Self {
        let alpha = (0..cnd.n_states())
            .map(|i| cnd.alpha(i as u16) as f32)
            .collect();
        AlphaTable {
            calculus: cnd.calculus(),
            rule: cnd.rule(),
            alpha,
        }
    }

    /// The calculus the table is indexed for.
    pub fn calculus(&self) -> Calculus {
        self.calculus
    }

    /// The CND rule set behind the table.
    pub fn rule(&self) -> CndRule {
        self.rule
    }

    /// alpha of state `index`, if in range.
    #[inline]
    pub fn get(&self, index: u16) -> Option<f32> {
        self.alpha.get(usize::from(index)).copied()
    }

    /// The whole table (length [`Calculus::n_states`]).
    pub fn as_slice(&self) -> &[f32] {
        &self.alpha
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    type TestResult = std::result::Result<(), Box<dyn std::error::Error>>;

    /// The spec's reference table, `data/spec/qtc_c_alpha.csv` (under `NEUROSYM_DATA` when set).
    fn reference_csv() -> PathBuf {
        crate::dataset::data_root(None).join(crate::dataset::QTC_ALPHA_TABLE)
    }

    #[test]
    fn generated_cnd_matches_reference_table() -> TestResult {
        let text = std::fs::read_to_string(reference_csv())?;
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("state,n_neighbours,alpha,n_neighbours_continuity,alpha_continuity")
        );
        let dom = Cnd::new(Calculus::C, CndRule::Dominance);
        let cont = Cnd::new(Calculus::C, CndRule::Continuity);
        let (dom_alpha, cont_alpha) = (AlphaTable::from_cnd(&dom), AlphaTable::from_cnd(&cont));
        let mut rows = 0u16;
        for line in lines.filter(|l| !l.trim().is_empty()) {
            let cols: Vec<&str> = line.split(',').collect();
            assert_eq!(cols.len(), 5, "{line}");
            let index = Calculus::C.parse_index(cols[0])?;
            // The table lists the states in our index order.
            assert_eq!(index, rows, "{line}");
            assert_eq!(dom.count(index), cols[1].parse::<usize>()?, "{line}");
            assert_eq!(format!("{:.6}", dom.alpha(index)), cols[2], "{line}");
            assert_eq!(cont.count(index), cols[3].parse::<usize>()?, "{line}");
            assert_eq!(format!("{:.6}", cont.alpha(index)), cols[4], "{line}");
            let a: f32 = cols[2].parse()?;
            assert!(
                (dom_alpha.get(index).unwrap_or(f32::NAN) - a).abs() < 1e-6,
                "{line}"
            );
            let a: f32 = cols[4].parse()?;
            assert!(
                (cont_alpha.get(index).unwrap_or(f32::NAN) - a).abs() < 1e-6,
                "{line}"
            );
            rows += 1;
        }
        assert_eq!(rows, 81);
        Ok(())
    }

    #[test]
    fn table_has_one_entry_per_state() {
        for calculus in Calculus::ALL {
            let t = AlphaTable::new(calculus, CndRule::Dominance);
            assert_eq!(t.as_slice().len(), calculus.n_states());
            assert!(t.as_slice().iter().all(|&a| a > 0.0 && a <= 1.0 / 3.0));
            assert_eq!(t.get(calculus.n_states() as u16), None);
        }
    }

    #[test]
    fn alpha_depends_only_on_zero_count() -> std::result::Result<(), crate::qtc::QtcError> {
        // Hence alpha is symmetric under k ↔ l (spec §3.6).
        for calculus in Calculus::ALL {
            let t = AlphaTable::new(calculus, CndRule::Dominance);
            for s in calculus.states() {
                let swapped = calculus.index(&s.swapped())?;
                assert_eq!(t.get(calculus.index(&s)?), t.get(swapped), "{calculus} {s}");
            }
        }
        Ok(())
    }
}
