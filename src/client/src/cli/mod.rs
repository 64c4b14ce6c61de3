//! Subcommands of the `neurosym` CLI. `qtc` (label pairs of tracks) and `cnd` (print a
//! conceptual neighbourhood) need no server: each is a function over a reader / writer that
//! returns the process exit code, so it is unit-testable without spawning the binary.
//! `predict`, `score`, `label`, `stream`, `models`, `health` and `stats` talk to a server
//! (`online` holds their shared
//! flags); `load` lives in [`crate::load`].
//!
//! Exit codes: 0 success; 1 some input lines failed (each answered with an error line), or
//! the server answered with an error reply; errors returned as `Err` (bad arguments, I/O,
//! connection) are the caller's to report (the binary uses 2).
//!
//! [`main`] (in `app`) is the whole command line: parsing, dispatch, exit codes.

mod app;
pub mod cnd;
pub mod control;
pub mod forecast_flags;
pub mod label;
pub mod online;
pub mod predict;
pub mod qtc;
pub mod score;
pub mod stream;

pub use app::main;

// The QTC flags (`--calculus`, `--q12`, `--rule`) take the core types themselves
// (`neurosym_core::qtc::{Calculus, Q12Rule, CndRule}`, `clap::ValueEnum` with its `clap` feature),
// shared with `neurosym-train`.
