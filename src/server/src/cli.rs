//! The `neurosym-server` command line: parses flags, sets up logging, and runs the service until
//! SIGINT/SIGTERM; `neurosym-server probe` is the container health check of a running one. A
//! library function ([`main`]) so that the container image's multi-call binary
//! (`neurosym-bundle`) runs the same code as the `neurosym-server` binary.

use std::net::SocketAddr;
use std::process::ExitCode;
use std::time::Duration;

use crate::{LogFormat, ServeArgs, ZenohArgs, init_logging, probe, run, shutdown_signal};
use anyhow::Context;
use clap::Parser;
use neurosym_proto::HealthStatus;

/// NeuroSyM forecast server: answers scene snapshots on neurosym/v1/predict/<model> over Zenoh.
#[derive(Debug, Parser)]
#[command(
    name = "neurosym-server",
    version,
    about,
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Log lines on stderr: text (coloured only on a terminal) or json (one object per line,
    /// for containers); RUST_LOG filters them [default: text].
    #[arg(
        long,
        env = "NEUROSYM_LOG_FORMAT",
        value_name = "FORMAT",
        value_enum,
        default_value_t
    )]
    log_format: LogFormat,
    #[command(flatten)]
    serve: ServeArgs,
    #[command(flatten)]
    zenoh: ZenohArgs,
}

#[derive(Debug, clap::Subcommand)]
enum Command {
    /// Ask the replica running in this container (its --probe-listen address) for its health:
    /// prints it as JSON and exits 0 when it is `ok`, 1 when it is `degraded` or `draining`, 2
    /// when it does not answer. For compose healthchecks and Kubernetes exec probes (readiness;
    /// liveness with --live).
    Probe(ProbeArgs),
}

#[derive(Debug, clap::Args)]
struct ProbeArgs {
    /// The replica's probe address (its --probe-listen).
    #[arg(long, env = "NEUROSYM_PROBE_LISTEN", default_value = "127.0.0.1:7449")]
    addr: SocketAddr,
    /// How long to wait for the answer, ms.
    #[arg(long, default_value_t = 2000)]
    timeout_ms: u64,
    /// Liveness: exit 0 whenever the replica answers, whatever its status. A `degraded`
    /// replica (a rejected model file, a queue near capacity) or a `draining` one is alive, and
    /// restarting it would not help: only one that does not answer (exit 2) is dead.
    #[arg(long)]
    live: bool,
}

/// The `neurosym-server` binary: parses the process's arguments, then serves until
/// SIGINT/SIGTERM (exit 0, 1 on a failure) or runs `probe` (exit 0 `ok`, 1 `degraded` or
/// `draining`, 2 no answer). Call it first thing in `main`, before any thread exists: it makes
/// the math libraries single-threaded (`neurosym_nets::default_single_threaded_math`).
pub fn main() -> ExitCode {
    neurosym_nets::default_single_threaded_math();
    let cli = Cli::parse();
    init_logging(cli.log_format);
    if let Some(Command::Probe(args)) = &cli.command {
        return run_probe(args);
    }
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

fn run_probe(args: &ProbeArgs) -> ExitCode {
    match probe(args.addr, Duration::from_millis(args.timeout_ms)) {
        Ok(health) => {
            println!("{}", serde_json::to_string(&health).unwrap_or_default());
            ExitCode::from(answered_exit_code(health.status, args.live))
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// `probe`'s exit code when the replica answered: 0 when it is `ok`, or whatever its status for
/// a liveness probe (`live`); 1 otherwise.
fn answered_exit_code(status: HealthStatus, live: bool) -> u8 {
    if live || status == HealthStatus::Ok {
        0
    } else {
        1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readiness_wants_ok_and_liveness_an_answer() {
        let codes = [
            HealthStatus::Ok,
            HealthStatus::Degraded,
            HealthStatus::Draining,
        ]
        .map(|s| (answered_exit_code(s, false), answered_exit_code(s, true)));
        assert_eq!(codes, [(0, 0), (1, 0), (1, 0)]);
    }

    #[test]
    fn probe_takes_live() -> Result<(), clap::Error> {
        let cli = Cli::try_parse_from(["neurosym-server", "probe", "--live"])?;
        assert!(matches!(
            cli.command,
            Some(Command::Probe(ProbeArgs { live: true, .. }))
        ));
        Ok(())
    }
}
