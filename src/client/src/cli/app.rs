//! The `neurosym` command line: parses, dispatches and maps failures to exit codes (0 ok, 1 a
//! server error reply, 2 usage, I/O or connection errors). A library function ([`main`]) so that
//! the container image's multi-call binary (`neurosym-bundle`) runs the same code as the
//! `neurosym` binary.

use std::io;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use tracing_subscriber::EnvFilter;

use crate::ClientError;
use crate::cli::{cnd, control, label, predict, qtc, score, stream};
use crate::load;

/// NeuroSyM command-line client.
#[derive(Parser)]
#[command(name = "neurosym", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Label pairs of tracks with QTC states: JSON Lines on stdin, one JSON line per pair out.
    Qtc(qtc::QtcArgs),
    /// Print the conceptual neighbourhood (neighbours, count, alpha) of a calculus.
    Cnd(cnd::CndArgs),
    /// Forecast a scene file (a JSON Snapshot) with a running server.
    Predict(predict::PredictArgs),
    /// Score a running server's forecasts on recorded trajectories (best-of-K ADE/FDE).
    Score(score::ScoreArgs),
    /// Label a scene file (a JSON Snapshot) with QTC states by a running server.
    Label(label::LabelArgs),
    /// Replay an ETH/UCY track file through the streaming mode, printing the forecasts.
    Stream(Box<stream::StreamArgs>),
    /// List the models the servers serve.
    Models(control::ControlArgs),
    /// Show the health of every server replica; exits 1 unless at least one answers and every
    /// one that answers is `ok`.
    Health(control::ControlArgs),
    /// Show the counters and latencies of one or every server replica.
    Stats(control::StatsArgs),
    /// Load-test a server: open loop (--rate) or closed loop (--concurrency).
    Load(Box<load::LoadArgs>),
}

/// The `neurosym` binary: parses the process's arguments, runs the subcommand and returns its
/// exit code (0 ok, 1 some input lines failed or the server answered with an error reply, 2
/// usage, I/O or connection errors; a closed stdout pipe counts as success).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let stdout = io::stdout().lock();
    let result = match &cli.command {
        Command::Qtc(args) => qtc::run(args, io::stdin().lock(), stdout),
        Command::Cnd(args) => cnd::run(args, stdout),
        online => run_online(online, stdout),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        // A closed pipe (`| head`) is not an error (ripgrep's convention).
        Err(e)
            if e.downcast_ref::<io::Error>()
                .is_some_and(|e| e.kind() == io::ErrorKind::BrokenPipe) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("neurosym: {e:#}");
            let server_said_no = e.chain().any(|c| {
                matches!(
                    c.downcast_ref::<ClientError>(),
                    Some(ClientError::Server { .. })
                )
            });
            ExitCode::from(if server_said_no { 1 } else { 2 })
        }
    }
}

/// Runs a subcommand that talks to a server, on a tokio runtime of its own.
fn run_online(command: &Command, out: impl io::Write) -> anyhow::Result<u8> {
    let filter =
        EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("warn,zenoh=error"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(io::stderr)
        .init();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    runtime.block_on(async {
        match command {
            Command::Predict(args) => predict::run(args, out).await,
            Command::Score(args) => score::run(args, out).await,
            Command::Label(args) => label::run(args, out).await,
            Command::Stream(args) => stream::run(args, out).await,
            Command::Models(args) => control::models(args, out).await,
            Command::Health(args) => control::health(args, out).await,
            Command::Stats(args) => control::stats(args, out).await,
            Command::Load(args) => load::run(args, out).await,
            Command::Qtc(_) | Command::Cnd(_) => {
                unreachable!("offline commands run without a runtime")
            }
        }
    })
}
