//! neurosym-client: the typed client of the NeuroSyM prediction service and the `neurosym` CLI.
//!
//! ```no_run
//! # async fn demo(snapshot: neurosym_proto::Snapshot) -> Result<(), neurosym_client::ClientError> {
//! use neurosym_client::{Client, ClientOptions};
//!
//! let client = Client::connect(zenoh::Config::default(), ClientOptions::default()).await?;
//! let forecast = client.predict(&snapshot, "default").await?;
//! println!("{} agents, {} steps", forecast.agents.len(), forecast.horizon);
//! # Ok(()) }
//! ```
//!
//! # Layout
//! - [`client`]: [`Client`]: predict (spread over replicas, one retry elsewhere), label
//!   (`neurosym/v1/qtc`), models, health, stats.
//! - [`stream`]: [`StreamHandle`], one stream of the streaming mode: publish frames, receive
//!   forecasts and errors.
//! - [`discovery`]: [`Discovery`], the live replica set from liveliness tokens, and
//!   [`ReplicaSet`], its round-robin rotation.
//! - [`options`]: [`ClientOptions`]: codec, timeout, retries, backoff.
//! - [`backoff`]: [`OverloadBackoff`], the delays before a predict is sent again after
//!   `overloaded`.
//! - [`error`]: [`ClientError`], every failure as a typed variant.
//! - [`zenoh_args`]: [`ZenohArgs`], zenoh's example flags, into a `zenoh::Config` (defined once, in
//!   `neurosym-proto` behind its `zenoh` feature, and re-exported here).
//! - [`cli`]: subcommands of the `neurosym` binary; `qtc` and `cnd` work offline, `predict`,
//!   `label`, `stream`, `models`, `health` and `stats` talk to a server.
//! - [`load`]: `neurosym load`, the load tester (open and closed loop, HDR latency report).

pub mod backoff;
pub mod cli;
pub mod client;
pub mod discovery;
pub mod error;
pub mod load;
pub mod options;
pub mod silence;
pub mod stream;
pub use neurosym_proto::zenoh_args;

pub use backoff::OverloadBackoff;
pub use client::{Client, Target};
pub use discovery::{Discovery, ReplicaSet};
pub use error::{ClientError, Result};
pub use options::{ClientOptions, DEFAULT_MAX_REPLY_BYTES, DEFAULT_TIMEOUT};
pub use stream::{StreamEvent, StreamHandle};
pub use zenoh_args::{ZenohArgs, ZenohConfigError, ZenohMode};
