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

/// One thread per forward: the workers are the parallelism (see the library docs). Must run
/// before any other thread exists, which is why it is the first line of `main`.
#[allow(unsafe_code)]
fn single_threaded_math() {
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        // SAFETY: called first thing in `main`, before the tokio runtime, zenoh or any other
        // thread starts, so nothing can read the environment concurrently.
        unsafe { std::env::set_var("RAYON_NUM_THREADS", "1") };
    }
}

fn main() -> ExitCode {
    single_threaded_math();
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
