//! `neurosym-train`: the trainer and evaluator of the NeuroSyM models.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod eval;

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
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval(args) => eval::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
