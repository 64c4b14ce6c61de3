//! `neurosym-train`: the trainer and evaluator of the NeuroSyM models.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use neurosym_train::{eval, qtc_stats, trainer};

/// NeuroSyM trainer and evaluator.
#[derive(Debug, Parser)]
#[command(name = "neurosym-train", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Evaluate a model (`cv` or a model file) on the ETH/UCY leave-one-out test splits.
    Eval(eval::EvalArgs),
    /// Train an SGAN-family model (sgan, neurosym-sgan, neurosym-sgan-const) into a model file.
    Train(Box<trainer::TrainArgs>),
    /// Measure the QTC state distribution per threshold on ETH/UCY (share of states with a `0`, alpha).
    QtcStats(qtc_stats::QtcStatsArgs),
}

/// candle on CPU is overhead-bound for these small models, and single-threaded math makes training
/// runs bit-reproducible (and resumable to the same result): default `RAYON_NUM_THREADS` to 1.
/// Setting the environment is only sound before any other thread exists, hence first in `main`.
#[allow(unsafe_code)]
fn single_threaded_math() {
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        // SAFETY: called first thing in `main`, before any thread is spawned.
        unsafe { std::env::set_var("RAYON_NUM_THREADS", "1") };
    }
}

fn main() -> ExitCode {
    single_threaded_math();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval(args) => eval::run(&args),
        Command::QtcStats(args) => qtc_stats::run(&args),
        Command::Train(args) => trainer::train(&args).and_then(|outcome| {
            println!("{}", serde_json::to_string_pretty(&outcome)?);
            Ok(())
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
