//! The four calculi (QTC_B, QTC_C, QTC_BC, QTC_C2) and their dense state indices.
//!
//! A state index is a `u16` in `0 .. n_states()`: the base-3 code of the state for QTC_B, QTC_C
//! and QTC_C2; for QTC_BC the 81 QTC_C states come first (0..=80, by code) and the 9 QTC_B states
//! after them (81..=89, `81 + code`). Index order is the documented listing order everywhere.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::error::{QtcError, Result};
use super::state::QtcState;

/// Index of the first 2-symbol state in QTC_BC (the 81 QTC_C states come first).
pub const BC_B_OFFSET: u16 = 81;

/// Which QTC variant to compute (spec §2.3).
///
/// With the `clap` feature it is a `clap::ValueEnum` with the short names `b`, `c`, `bc`, `c2`
/// (the serde names `qtc_b` … are aliases), so every binary's `--calculus`-like flag is this type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Calculus {
    /// QTC_B: q1 q2 (towards/away), 9 states.
    #[serde(rename = "qtc_b")]
    #[cfg_attr(feature = "clap", value(alias = "qtc_b"))]
    B,
    /// QTC_C (= QTC_C1): q1..q4, 81 states; the NeuroSyM default.
    #[default]
    #[serde(rename = "qtc_c")]
    #[cfg_attr(feature = "clap", value(aliases = ["qtc_c", "c1", "qtc_c1"]))]
    C,
    /// QTC_BC: the QTC_C state within `bc_distance` (now samples, `≤`), else the QTC_B state;
    /// 90 states.
    #[serde(rename = "qtc_bc")]
    #[cfg_attr(feature = "clap", value(alias = "qtc_bc"))]
    Bc,
    /// QTC_C2: q1..q4 plus q5 (relative speed) and q6 (relative angle), 729 states.
    #[serde(rename = "qtc_c2")]
    #[cfg_attr(feature = "clap", value(alias = "qtc_c2"))]
    C2,
}

impl Calculus {
    /// All calculi.
    pub const ALL: [Calculus; 4] = [Calculus::B, Calculus::C, Calculus::Bc, Calculus::C2];

    /// The serde / configuration name (`qtc_b`, `qtc_c`, `qtc_bc`, `qtc_c2`).
    pub const fn name(self) -> &'static str {
        match self {
            Calculus::B => "qtc_b",
            Calculus::C => "qtc_c",
            Calculus::Bc => "qtc_bc",
            Calculus::C2 => "qtc_c2",
        }
    }

    /// Number of states (9, 81, 90, 729): the length of every per-state table.
    pub const fn n_states(self) -> usize {
        match self {
            Calculus::B => 9,
            Calculus::C => 81,
            Calculus::Bc => 90,
            Calculus::C2 => 729,
        }
    }

    /// Symbols of the longest state (2, 4, 4, 6).
    pub const fn max_symbols(self) -> usize {
        match self {
            Calculus::B => 2,
            Calculus::C | Calculus::Bc => 4,
            Calculus::C2 => 6,
        }
    }

    /// The state with dense index `index`, if in range.
    pub fn state(self, index: u16) -> Option<QtcState> {
        match self {
            Calculus::B => QtcState::from_code(index, 2),
            Calculus::C => QtcState::from_code(index, 4),
            Calculus::C2 => QtcState::from_code(index, 6),
            Calculus::Bc if index < BC_B_OFFSET => QtcState::from_code(index, 4),
            Calculus::Bc => QtcState::from_code(index - BC_B_OFFSET, 2),
        }
    }

    /// Dense index of `state`; fails if the state does not belong to this calculus.
    pub fn index(self, state: &QtcState) -> Result<u16> {
        let n = state.n_symbols();
        match (self, n) {
            (Calculus::B, 2) | (Calculus::C, 4) | (Calculus::C2, 6) | (Calculus::Bc, 4) => {
                Ok(state.code())
            }
            (Calculus::Bc, 2) => Ok(BC_B_OFFSET + state.code()),
            _ => Err(QtcError::StateNotInCalculus {
                state: state.to_string(),
                calculus: self.name(),
            }),
        }
    }

    /// Every state in index order.
    pub fn states(self) -> impl Iterator<Item = QtcState> {
        // Every index below n_states() decodes (n_states() <= 729 fits in u16).
        (0..self.n_states() as u16).filter_map(move |i| self.state(i))
    }

    /// Parses a state string and checks that it belongs to this calculus; returns its index.
    pub fn parse_index(self, text: &str) -> Result<u16> {
        self.index(&text.parse::<QtcState>()?)
    }
}

impl fmt::Display for Calculus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Error of [`Calculus::from_str`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown QTC calculus {0:?}: expected qtc_b, qtc_c, qtc_bc or qtc_c2 (or b, c, bc, c2)")]
pub struct UnknownCalculus(pub String);

impl FromStr for Calculus {
    type Err = UnknownCalculus;

    /// Accepts the serde names (`qtc_c`) and the short CLI names (`c`), case-insensitively;
    /// `qtc_c1` / `c1` are accepted for QTC_C.
    fn from_str(s: &str) -> std::result::Result<Self, Self::Err> {
        let lower = s.to_ascii_lowercase();
        let short = lower.strip_prefix("qtc_").unwrap_or(&lower);
        match short {
            "b" => Ok(Calculus::B),
            "c" | "c1" => Ok(Calculus::C),
            "bc" => Ok(Calculus::Bc),
            "c2" => Ok(Calculus::C2),
            _ => Err(UnknownCalculus(s.to_owned())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_round_trip_every_calculus() -> Result<()> {
        for c in Calculus::ALL {
            let states: Vec<QtcState> = c.states().collect();
            assert_eq!(states.len(), c.n_states(), "{c}");
            for (i, s) in states.iter().enumerate() {
                assert_eq!(usize::from(c.index(s)?), i, "{c} {s}");
            }
            assert_eq!(c.state(c.n_states() as u16), None, "{c}");
        }
        Ok(())
    }

    #[test]
    fn bc_lists_c_states_then_b_states() -> Result<()> {
        assert_eq!(Calculus::Bc.parse_index("----")?, 0);
        assert_eq!(Calculus::Bc.parse_index("++++")?, 80);
        assert_eq!(Calculus::Bc.parse_index("--")?, 81);
        assert_eq!(Calculus::Bc.parse_index("++")?, 89);
        Ok(())
    }

    #[test]
    fn index_rejects_foreign_states() {
        assert!(Calculus::C.parse_index("--").is_err());
        assert!(Calculus::B.parse_index("----").is_err());
        assert!(Calculus::Bc.parse_index("------").is_err());
        assert!(Calculus::C2.parse_index("----").is_err());
    }

    #[test]
    fn serde_and_cli_names() -> std::result::Result<(), serde_json::Error> {
        assert_eq!(serde_json::to_string(&Calculus::Bc)?, "\"qtc_bc\"");
        assert_eq!(
            serde_json::from_str::<Calculus>("\"qtc_c2\"")?,
            Calculus::C2
        );
        for c in Calculus::ALL {
            assert_eq!(c.name().parse::<Calculus>(), Ok(c));
            assert_eq!(c.name()[4..].parse::<Calculus>(), Ok(c));
        }
        assert_eq!("QTC_C1".parse::<Calculus>(), Ok(Calculus::C));
        assert!("qtc_d".parse::<Calculus>().is_err());
        Ok(())
    }
}
