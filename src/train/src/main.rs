//! `neurosym-train`: the trainer and evaluator of the NeuroSyM models.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use neurosym_train::{curves, eval, legacy_args, plot, qtc_stats, train_command};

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
    /// Train a model into a model file: `train sgan` (SGAN family) or `train darnn` (DA-RNN).
    #[command(subcommand)]
    Train(train_command::TrainCommand),
    /// Measure the QTC state distribution per threshold on ETH/UCY (share of states with a `0`, alpha).
    QtcStats(qtc_stats::QtcStatsArgs),
    /// Draw test windows with observed tracks, ground truth and K samples per model (PNG).
    Plot(plot::PlotArgs),
    /// Draw what a ROS 2 robot received (MarkerArray paths, tracks) from `rmw_node.py run` output (PNG).
    PlotRos2(neurosym_train::plot_ros2::PlotRos2Args),
    /// Draw validation ADE and FDE against iterations for runs of any family, from their model
    /// files, with an optional reference line (PNG).
    Curves(curves::CurvesArgs),
    /// Draw café test windows with DA-RNN forecasts, CV and the ground truth (PNG).
    PlotCafe(neurosym_train::darnn::cafe_plot::CafePlotArgs),
    /// Choose the CV-S spread on the leave-one-out train splits (grid search per protocol and horizon).
    TuneCv(neurosym_train::tune_cv::TuneCvArgs),
    /// Choose an SGAN-family model's sampling σ of z on the val split; write the tuned model file.
    TuneNoise(neurosym_train::tune_noise::TuneNoiseArgs),
    /// Write a recipe's leave-one-out test numbers (recipe-table JSON lines) into a model's manifest.
    RecordHeldOut(neurosym_train::held_out::HeldOutArgs),
    /// Write what a planner should ask a model for into its manifest (`neurosym models` shows it).
    Annotate(neurosym_train::annotate::AnnotateArgs),
}

fn main() -> ExitCode {
    // Before any thread exists (see the function's docs).
    neurosym_nets::default_single_threaded_math();
    let (argv, legacy) = legacy_args::upgrade(std::env::args_os().collect());
    if legacy {
        eprintln!(
            "note: `train --arch …` is the old spelling, read as `train sgan|darnn …` \
             (docs/training.md)"
        );
    }
    let cli = Cli::parse_from(argv);
    let result = match cli.command {
        Command::Eval(args) => eval::run(&args),
        Command::QtcStats(args) => qtc_stats::run(&args),
        Command::Plot(args) => plot::run(&args),
        Command::Curves(args) => curves::run(&args),
        Command::PlotRos2(args) => neurosym_train::plot_ros2::run(&args),
        Command::PlotCafe(args) => neurosym_train::darnn::cafe_plot::run(&args),
        Command::TuneCv(args) => neurosym_train::tune_cv::run(&args),
        Command::TuneNoise(args) => neurosym_train::tune_noise::run(&args),
        Command::RecordHeldOut(args) => neurosym_train::held_out::run(&args),
        Command::Annotate(args) => neurosym_train::annotate::run(&args),
        Command::Train(command) => train_command::run(&command).and_then(|outcome| {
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
