//! End-to-end tests: a real `neurosym-server` and a zenoh client over loopback, one binary of
//! topic modules (ripgrep style). Run with `cargo test -p neurosym-e2e --release`.

#![allow(clippy::unwrap_used)] // tests may unwrap

mod control;
mod darnn;
mod data;
mod deadline;
mod errors;
mod metrics;
mod modes;
mod overload;
mod predict;
mod qtc;
mod reload;
mod ros2;
mod shutdown;
mod stream;
