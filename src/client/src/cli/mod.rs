//! Subcommands of the `neurosym` CLI. `qtc` (label pairs of tracks) and `cnd` (print a
//! conceptual neighbourhood) need no server: each is a function over a reader / writer that
//! returns the process exit code, so it is unit-testable without spawning the binary.
//! `predict`, `models`, `health` and `stats` talk to a server (`online` holds their shared
//! flags); `load` lives in [`crate::load`].
//!
//! Exit codes: 0 success; 1 some input lines failed (each answered with an error line), or
//! the server answered with an error reply; errors returned as `Err` (bad arguments, I/O,
//! connection) are the caller's to report (the binary uses 2).

pub mod cnd;
pub mod control;
pub mod online;
pub mod predict;
pub mod qtc;

use clap::ValueEnum;
use neurosym_core::qtc::Calculus;

/// `--calculus` values: the short names of the four calculi.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CalculusArg {
    /// QTC_B: q1 q2.
    #[value(alias = "qtc_b")]
    B,
    /// QTC_C (= QTC_C1): q1..q4.
    #[value(alias = "qtc_c")]
    C,
    /// QTC_BC: QTC_C within the BC distance, else QTC_B.
    #[value(alias = "qtc_bc")]
    Bc,
    /// QTC_C2: q1..q6.
    #[value(alias = "qtc_c2")]
    C2,
}

impl From<CalculusArg> for Calculus {
    fn from(c: CalculusArg) -> Self {
        match c {
            CalculusArg::B => Calculus::B,
            CalculusArg::C => Calculus::C,
            CalculusArg::Bc => Calculus::Bc,
            CalculusArg::C2 => Calculus::C2,
        }
    }
}
