//! `neurosym-train`: the trainer and evaluator of the NeuroSyM models.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use neurosym_train::{eval, plot, qtc_stats, trainer};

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
    /// Draw test windows with observed tracks, ground truth and K samples per model (PNG).
    Plot(plot::PlotArgs),
}

fn main() -> ExitCode {
    // Before any thread exists (see the function's docs).
    neurosym_nets::default_single_threaded_math();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval(args) => eval::run(&args),
        Command::QtcStats(args) => qtc_stats::run(&args),
        Command::Plot(args) => plot::run(&args),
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
