//! The flags every training run has, whatever it trains (`neurosym-train train sgan|darnn`): the
//! seed and budget, how often to validate and checkpoint, where the model file and the run
//! directory go, resuming, and the final evaluation.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use serde::Serialize;

/// Flags shared by every `neurosym-train train` subcommand (flattened into each).
///
/// The serialised fields (all but `resume`, `stop_after`, `data_root`, `quiet`) are part of the
/// arguments a checkpoint records and `--resume` compares.
#[derive(Debug, Clone, Args, Serialize)]
pub struct RunArgs {
    /// Seed of everything random in the run (init, batches, noise, labels).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Iterations; default from --epochs (each subcommand states its formula).
    #[arg(long)]
    pub iterations: Option<u64>,
    /// Validate every N iterations (and at the last).
    #[arg(long, default_value_t = 300)]
    pub val_every: u64,
    /// Write a checkpoint every N iterations (and at the last).
    #[arg(long, default_value_t = 100)]
    pub checkpoint_every: u64,
    /// The model file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Directory of the checkpoint and the log (default: `<out>.run/`).
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// Continue from the run directory's checkpoint.
    #[arg(long)]
    #[serde(skip)]
    pub resume: bool,
    /// Stop (as if killed) right after the checkpoint of this iteration; for testing resume.
    #[arg(long, hide = true)]
    #[serde(skip)]
    pub stop_after: Option<u64>,
    /// Use at most this many windows of each split (tiny runs and tests).
    #[arg(long)]
    pub max_windows: Option<usize>,
    /// Final evaluation of the written model: none, val, test or val,test.
    #[arg(long, value_enum, default_value_t = FinalEval::ValTest)]
    pub final_eval: FinalEval,
    /// Data root (eth_ucy/, jrdb/); default $NEUROSYM_DATA, else the checkout's data directory.
    #[arg(long, env = "NEUROSYM_DATA")]
    #[serde(skip)]
    pub data_root: Option<PathBuf>,
    /// Show no progress bar.
    #[arg(long)]
    #[serde(skip)]
    pub quiet: bool,
}

impl RunArgs {
    /// Checks the counts that must be positive.
    pub fn validate(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.val_every > 0 && self.checkpoint_every > 0,
            "--val-every and --checkpoint-every must be positive"
        );
        Ok(())
    }
}

/// Which splits the final evaluation of the written model covers (`--final-eval`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
pub enum FinalEval {
    /// No final evaluation.
    #[value(name = "none")]
    #[serde(rename = "none")]
    Skip,
    /// The validation split.
    #[value(name = "val")]
    #[serde(rename = "val")]
    Val,
    /// The test split (a held-out scene has one; `--dataset all` has none).
    #[value(name = "test")]
    #[serde(rename = "test")]
    Test,
    /// Both.
    #[value(name = "val,test", alias = "test,val")]
    #[serde(rename = "val,test")]
    ValTest,
}

impl FinalEval {
    /// Whether the split named `split` (`val` or `test`) is evaluated.
    pub fn includes(self, split: &str) -> bool {
        match self {
            FinalEval::Skip => false,
            FinalEval::Val => split == "val",
            FinalEval::Test => split == "test",
            FinalEval::ValTest => split == "val" || split == "test",
        }
    }
}
