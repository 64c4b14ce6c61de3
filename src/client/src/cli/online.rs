//! What the subcommands that talk to a server share: the codec and output-format flags, the
//! connection flags, and opening a [`Client`] from them.

use std::time::Duration;

use anyhow::Context;
use clap::{Args, ValueEnum};
use neurosym_proto::Codec;

use crate::client::Client;
use crate::options::ClientOptions;
use crate::zenoh_args::ZenohArgs;

/// How long `predict` waits for the first replica to be discovered before it falls back to
/// the shared key.
const DISCOVERY_WAIT: Duration = Duration::from_millis(500);

/// `--codec` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CodecArg {
    /// bincode 2: compact and fastest, for Rust clients.
    Bincode,
    /// JSON: what every other language sends.
    Json,
}

impl From<CodecArg> for Codec {
    fn from(c: CodecArg) -> Self {
        match c {
            CodecArg::Bincode => Codec::Bincode,
            CodecArg::Json => Codec::Json,
        }
    }
}

/// `--format` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutputFormat {
    /// A few lines for people.
    Table,
    /// The full reply as pretty JSON, for programs.
    Json,
}

/// The flags every forecasting subcommand shares (`predict`, `score`, `label`, `stream`): the
/// request codec, the output format and the connection.
#[derive(Debug, Clone, Args)]
pub struct OnlineArgs {
    /// Request codec; the reply comes back in the same one.
    #[arg(long, value_enum, default_value_t = CodecArg::Bincode)]
    pub codec: CodecArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = OutputFormat::Table)]
    pub format: OutputFormat,
    /// Connection flags.
    #[command(flatten)]
    pub connect: ConnectArgs,
}

impl OnlineArgs {
    /// Opens a client in the chosen codec (`discover`: as [`ConnectArgs::connect`]).
    pub async fn connect(&self, discover: bool) -> anyhow::Result<Client> {
        self.connect.connect(self.codec.into(), discover).await
    }
}

/// Connection flags of the online subcommands.
#[derive(Debug, Clone, Args)]
pub struct ConnectArgs {
    /// How long to wait for a reply, milliseconds.
    #[arg(long, default_value_t = 2000, value_name = "MS")]
    pub timeout_ms: u64,
    /// Zenoh session flags.
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}

impl ConnectArgs {
    /// The per-attempt timeout.
    pub fn timeout(&self) -> Duration {
        Duration::from_millis(self.timeout_ms)
    }

    /// Opens a client with these flags and `codec`. With `discover`, it gives discovery a
    /// moment to find the replicas, so that the first predict goes to a replica key (it falls
    /// back to the shared key otherwise); control queries need no discovery.
    pub async fn connect(&self, codec: Codec, discover: bool) -> anyhow::Result<Client> {
        let config =
            zenoh::Config::try_from(&self.zenoh).context("building the zenoh configuration")?;
        let opts = ClientOptions {
            codec,
            timeout: self.timeout(),
            discovery: discover,
            ..ClientOptions::default()
        };
        let client = Client::connect(config, opts).await?;
        if discover {
            client
                .wait_for_replicas(1, DISCOVERY_WAIT.min(self.timeout()))
                .await;
        }
        Ok(client)
    }
}
