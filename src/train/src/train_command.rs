//! `neurosym-train train`: one subcommand per model family (`sgan`, `darnn`), each run by the one
//! training loop ([`crate::learner::train`]).

use anyhow::Result;
use clap::Subcommand;
use neurosym_core::rng::Rng;

use crate::darnn::{DarnnArgs, DarnnTrainer};
use crate::learner::{TrainOutcome, train};
use crate::sgan::{SganArgs, SganTrainer};

/// The model family to train.
#[derive(Debug, Clone, Subcommand)]
pub enum TrainCommand {
    /// SGAN, NeuroSyM-SGAN or the constant-alpha ablation on ETH/UCY (docs/training.md).
    Sgan(Box<SganArgs>),
    /// DA-RNN or NeuroSyM DA-RNN on the JRDB café scene (docs/darnn.md).
    Darnn(Box<DarnnArgs>),
}

/// Runs (or resumes) a training run and writes its model file.
pub fn run(command: &TrainCommand) -> Result<TrainOutcome> {
    match command {
        TrainCommand::Sgan(args) => {
            let mut rng = Rng::new(args.run.seed);
            let trainer = SganTrainer::new(args, &mut rng)?;
            train(trainer, rng, &args.run)
        }
        TrainCommand::Darnn(args) => {
            let mut rng = Rng::new(args.run.seed);
            let trainer = DarnnTrainer::new(args, &mut rng)?;
            train(trainer, rng, &args.run)
        }
    }
}
