//! `neurosym-server`: parses flags, sets up logging, and runs the service until SIGINT/SIGTERM.

use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;
use neurosym_server::{ServeArgs, ZenohArgs, run, shutdown_signal};
use tracing_subscriber::EnvFilter;

/// NeuroSyM forecast server: answers scene snapshots on neurosym/v1/predict/<model> over Zenoh.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    #[command(flatten)]
    serve: ServeArgs,
    #[command(flatten)]
    zenoh: ZenohArgs,
}

fn main() -> ExitCode {
    // Before any thread exists (see the function's docs).
    neurosym_nets::default_single_threaded_math();
    let filter =
        EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info,zenoh=warn"));
    tracing_subscriber::fmt().with_env_filter(filter).init();
    let cli = Cli::parse();
    match serve(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{e:#}");
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn serve(cli: &Cli) -> anyhow::Result<()> {
    let cfg = cli
        .serve
        .load()
        .context("loading the service configuration")?;
    let zenoh = zenoh::Config::try_from(&cli.zenoh).context("building the zenoh configuration")?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    runtime.block_on(run(cfg, zenoh, shutdown_signal()))
}
