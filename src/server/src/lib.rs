//! `neurosym-server`: the NeuroSyM forecast service over Zenoh.
//!
//! A planner sends a scene [`Snapshot`](neurosym_proto::Snapshot) as a zenoh query on
//! `neurosym/v1/predict/<model>`; the service answers exactly once, with a
//! [`Forecast`](neurosym_proto::Forecast) or an [`ErrorReply`](neurosym_proto::ErrorReply)
//! (`docs/protocol.md` describes the behaviour a client sees). Library entry point: [`run`],
//! which takes the whole [`ServeConfig`], a `zenoh::Config` and a shutdown future (mini-redis
//! style: `main` passes [`shutdown_signal`], tests a oneshot).
//!
//! # Layout
//!
//! The modules are private; the API is [`run`], its [`ServeConfig`] (with [`ServeArgs`], the
//! flags that override it, and [`ZenohArgs`]), [`shutdown_signal`], [`probe()`] and [`main`]
//! (the whole `neurosym-server` command line).
//!
//! - `cli`: [`main`], the `neurosym-server` command line (serve, `probe`), shared by the
//!   `neurosym-server` binary and the container image's multi-call `neurosym-bundle`.
//! - `config`: [`ServeConfig`], every setting, from a TOML file.
//! - `serve_args`: [`ServeArgs`], the flags / `NEUROSYM_*` variables that override it.
//! - [`ZenohArgs`]: zenoh's example flags, into a `zenoh::Config` (defined once, in
//!   `neurosym-proto` behind its `zenoh` feature, and re-exported here).
//! - `service`: [`run`]: session, queryables, liveliness token, orderly shutdown.
//! - `queue`: `BatchQueue`, bounded, non-blocking push, batch takes.
//! - `worker`: inference threads: batch per model, one forward, an answer per request (no
//!   transport: a queued request is a `worker::Request`).
//! - `prepare`: snapshot → model input (decode, validate, resample, warnings).
//! - `forecast`: model output → [`Forecast`](neurosym_proto::Forecast).
//! - `interaction`: the pairwise QTC block of `include_interactions`.
//! - `qtc`: `QtcService`, the labeller as a service (`neurosym/v1/qtc`): its queryable, queue
//!   and thread.
//! - `stream`: `StreamService`, the streaming mode (`neurosym/v1/observe/*` in,
//!   `neurosym/v1/forecast/<stream>` out): inbox, per-stream histories; forecasts go through the predict queue.
//! - `reply`: `Responder`, a zenoh query as a worker request (exactly one reply per query), and
//!   the one mapping from `ServeError` to an `ErrorReply`.
//! - `error`: `ServeError`, every failure as a typed variant.
//! - `registry`: `ModelRegistry`, the served models behind an `ArcSwap`.
//! - `watcher`: `Watcher`, the models-folder poller (hot reload).
//! - `stats`: `ServerStats`, counters and HDR latency histograms, since start and (`window`)
//!   over the last minute, feeding `metrics` too; `outcome`: their per-outcome counter layout.
//! - `metrics`: `Metrics`, the Prometheus series; `metrics_http`: the `/metrics` listener
//!   (`--metrics-listen`).
//! - [`logging`]: [`LogFormat`] (`--log-format text|json`) and [`init_logging`].
//! - `shutdown`: [`shutdown_signal`] and the `Shutdown` listener.
//! - `probe`: the container health probe: a local listener answering this replica's health,
//!   and [`probe()`], its client (`neurosym-server probe`).
//!
//! # Threads
//!
//! Zenoh's threads run the callbacks, which only check and queue; `workers` dedicated OS threads
//! run every decode and forward (no candle call ever runs on an async executor); tokio runs the
//! watcher and the shutdown sequence. Each forward is meant to run single-threaded
//! (`RAYON_NUM_THREADS=1`, set by the binary unless already set), parallelism coming from the
//! workers: the models' matrices are too small for intra-op threads to pay off.

mod cli;
mod config;
mod config_error;
mod entry;
mod error;
mod forecast;
mod interaction;
pub mod logging;
mod metrics;
mod metrics_http;
mod outcome;
mod prepare;
mod probe;
mod qtc;
mod queue;
mod registry;
mod reload_result;
mod reply;
mod ros2;
mod ros2_config;
mod serve_args;
mod service;
mod shutdown;
mod stats;
mod stream;
mod stream_config;
mod watcher;
mod window;
mod worker;

pub use cli::main;
pub use config::{CvConfig, Limits, ModesConfig, ResampleConfig, ServeConfig};
pub use config_error::ConfigError;
pub use logging::{LogFormat, init_logging};
pub use neurosym_proto::zenoh_args::{ZenohArgs, ZenohConfigError, ZenohMode};
pub use probe::probe;
pub use ros2_config::{MAX_PATHS, Ros2Config};
pub use serve_args::ServeArgs;
pub use service::run;
pub use shutdown::shutdown_signal;
pub use stream_config::StreamConfig;
