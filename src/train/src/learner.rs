//! The one training loop of every model family: run files, resume, validation, checkpoints, the
//! progress bar, `--stop-after` and the final model file, generic over a [`Trainable`] (the SGAN
//! family's `sgan::SganTrainer`, DA-RNN's `darnn::DarnnTrainer`; this module knows neither).
//!
//! A run killed at any moment and restarted with `--resume` continues from its last checkpoint and
//! ends with the same model file tensors as an uninterrupted run (single-threaded CPU): the loop
//! checkpoints the RNG and the loader, the trainable its weights and optimiser state.

use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Result;
use candle_core::Tensor;
use neurosym_core::metrics::MetricSummary;
use neurosym_core::rng::Rng;
use neurosym_nets::model_file::{Manifest, unix_now, write_model_file};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::batch::Loader;
use crate::checkpoint::{CheckpointMeta, read_checkpoint, write_checkpoint};
use crate::progress::{WallClock, due, progress_bar};
use crate::run_args::{FinalEval, RunArgs};
use crate::run_files::RunFiles;

/// A model family the loop can train: one step, validation, the state a checkpoint holds, and the
/// model file it ends with.
pub trait Trainable {
    /// The safetensors metadata key of this family's checkpoints.
    const CHECKPOINT_KEY: &'static str;
    /// What one [`step`](Self::step) reports (its losses), for the next validation record.
    type Losses;
    /// One validation: a JSON line of `train.log`, kept in the checkpoint and the manifest.
    type Record: Serialize + DeserializeOwned;
    /// The family's own checkpoint metadata (optimiser step counts, …), beside [`Self::state`]'s
    /// tensors.
    type Meta: Serialize + DeserializeOwned;

    /// The arguments that define the run, recorded in the checkpoint and compared on resume.
    fn run_args(&self) -> Result<serde_json::Value>;
    /// Iterations of the whole run.
    fn iterations(&self) -> u64;
    /// The batch loader at the start of the run.
    fn loader(&self) -> Loader;
    /// The data and budget, for the log's start line.
    fn describe(&self) -> String;
    /// Training iteration `iteration` (0-based): draws its batches from `loader` and its noise
    /// from `rng`, updates the weights. Fails when a loss is not finite.
    fn step(&mut self, iteration: u64, loader: &mut Loader, rng: &mut Rng) -> Result<Self::Losses>;
    /// Validates after `iteration` iterations (in epoch `epoch`); `last` is the last step's losses.
    fn validate(&mut self, iteration: u64, epoch: u64, last: &Self::Losses)
    -> Result<Self::Record>;
    /// Whether the run should end now, after a validation (early stopping); the model file is
    /// written as if the budget were spent. Never, unless the family says so.
    fn stop_early(&self) -> bool {
        false
    }
    /// The progress bar's message for a validation record.
    fn progress_message(record: &Self::Record) -> String;
    /// The checkpoint's tensors and the family's metadata.
    fn state(&mut self) -> Result<(HashMap<String, Tensor>, Self::Meta)>;
    /// Restores [`Self::state`] from a checkpoint.
    fn restore(&mut self, tensors: &HashMap<String, Tensor>, meta: &Self::Meta) -> Result<()>;
    /// The model file's manifest (no metrics yet) and tensors, after the run.
    fn model_file(
        &mut self,
        run: &FinishedRun<'_, Self::Record>,
    ) -> Result<(Manifest, HashMap<String, Tensor>)>;
    /// The final evaluation of split `split` (`val` or `test`) of the model file `bytes` (as
    /// written, read back, through the loader the server and `eval` use); `None` when the run
    /// has no windows of that split.
    fn evaluate_final(
        &self,
        bytes: &[u8],
        manifest: &Manifest,
        split: &str,
    ) -> Result<Option<FinalSplit>>;
}

/// One split's final evaluation.
pub struct FinalSplit {
    /// Its metrics as the JSON of `train.log`'s `final <split>:` line.
    pub line: String,
    /// The manifest's summary of them.
    pub summary: MetricSummary,
    /// Whether the line also goes into the manifest's recipe, as `final_<split>` (where the
    /// summary drops numbers the family reports).
    pub in_recipe: bool,
}

/// What the loop knows when the run is done, for the manifest.
pub struct FinishedRun<'a, R> {
    /// The model name (the file stem of `--out`).
    pub name: String,
    /// Iterations run in total.
    pub iterations: u64,
    /// Wall seconds in total, across resumes.
    pub seconds: f64,
    /// Creation time of the model file, seconds since the Unix epoch.
    pub created_at: f64,
    /// Every validation record.
    pub history: &'a [R],
}

/// What a finished run reports.
#[derive(Debug, Clone, Serialize)]
pub struct TrainOutcome {
    /// The model file written.
    pub out: PathBuf,
    /// Iterations run in total.
    pub iterations: u64,
    /// Wall seconds in total (across resumes).
    pub seconds: f64,
    /// Final metrics (`val`, `test`).
    pub metrics: BTreeMap<String, MetricSummary>,
}

/// Runs (or, with `--resume`, continues) the training of `t`, whose weights were drawn from `rng`,
/// and writes the model file.
pub fn train<T: Trainable>(mut t: T, rng: Rng, args: &RunArgs) -> Result<TrainOutcome> {
    args.validate()?;
    let mut run = RunFiles::open(args)?;
    let (mut meta, mut rng) = start_or_resume(&mut t, rng, &mut run, args)?;
    let iterations = t.iterations();
    let bar = progress_bar(args.quiet, iterations, meta.iteration);
    let clock = WallClock::start(meta.elapsed_s);
    while meta.iteration < iterations {
        let losses = t.step(meta.iteration, &mut meta.loader, &mut rng)?;
        meta.iteration += 1;
        bar.inc(1);
        if due(meta.iteration, args.val_every, iterations) {
            let record = t.validate(meta.iteration, meta.loader.epoch, &losses)?;
            bar.set_message(T::progress_message(&record));
            writeln!(run.log, "{}", serde_json::to_string(&record)?)?;
            meta.history.push(record);
            if t.stop_early() {
                writeln!(run.log, "stopped early at iteration {}", meta.iteration)?;
                break;
            }
        }
        if due(meta.iteration, args.checkpoint_every, iterations) {
            meta.rng = rng.state();
            meta.elapsed_s = clock.seconds();
            let (tensors, family) = t.state()?;
            meta.family = family;
            write_checkpoint(&run.checkpoint, T::CHECKPOINT_KEY, &tensors, &meta)?;
            run.stop_if_asked(args, meta.iteration, &bar)?;
        }
    }
    bar.finish();
    let seconds = clock.seconds();
    let done = meta.iteration;
    writeln!(
        run.log,
        "trained {done} iterations in {seconds:.1} s ({:.4} s/iteration)",
        seconds / done.max(1) as f64
    )?;
    let finished = FinishedRun {
        name: model_name(&args.out),
        iterations: done,
        seconds,
        created_at: unix_now(),
        history: &meta.history,
    };
    write_final_model(&mut t, &finished, &mut run, &args.out, args.final_eval)
}

/// The checkpoint metadata of a trainable.
type MetaOf<T> = CheckpointMeta<<T as Trainable>::Meta, <T as Trainable>::Record>;

/// The loop's state at the start: fresh (and logged), or read from the checkpoint with `--resume`
/// (the trainable's state restored, the arguments checked).
fn start_or_resume<T: Trainable>(
    t: &mut T,
    rng: Rng,
    run: &mut RunFiles,
    args: &RunArgs,
) -> Result<(MetaOf<T>, Rng)> {
    let args_json = t.run_args()?;
    if run.resuming(args)? {
        let (saved, tensors): (MetaOf<T>, _) = read_checkpoint(&run.checkpoint, T::CHECKPOINT_KEY)?;
        run.ensure_same_args(&saved.args, &args_json)?;
        t.restore(&tensors, &saved.family)?;
        writeln!(run.log, "resumed at iteration {}", saved.iteration)?;
        let rng = Rng::from_state(saved.rng);
        return Ok((saved, rng));
    }
    writeln!(run.log, "start: {}; args {}", t.describe(), args_json)?;
    let meta = CheckpointMeta {
        args: args_json,
        iteration: 0,
        rng: rng.state(),
        loader: t.loader(),
        family: t.state()?.1,
        history: Vec::new(),
        elapsed_s: 0.0,
    };
    Ok((meta, rng))
}

/// Writes the model file: manifest and tensors from the trainable, the final metrics of the splits
/// `final_eval` names measured on the file's own bytes, each logged.
fn write_final_model<T: Trainable>(
    t: &mut T,
    finished: &FinishedRun<'_, T::Record>,
    run: &mut RunFiles,
    out: &Path,
    final_eval: FinalEval,
) -> Result<TrainOutcome> {
    let (mut manifest, tensors) = t.model_file(finished)?;
    let bytes = run.probe_model_file(&manifest, &tensors)?;
    for split in ["val", "test"] {
        if !final_eval.includes(split) {
            continue;
        }
        let Some(done) = t.evaluate_final(&bytes, &manifest, split)? else {
            continue;
        };
        writeln!(run.log, "final {split}: {}", done.line)?;
        if let Some(tr) = manifest.training.as_mut().filter(|_| done.in_recipe) {
            tr.recipe
                .insert(format!("final_{split}"), serde_json::from_str(&done.line)?);
        }
        manifest.metrics.insert(split.to_string(), done.summary);
    }
    write_model_file(out, &manifest, &tensors)?;
    writeln!(run.log, "wrote {}", out.display())?;
    Ok(TrainOutcome {
        out: out.to_path_buf(),
        iterations: finished.iterations,
        seconds: finished.seconds,
        metrics: manifest.metrics,
    })
}

/// The model's name: the file stem of `--out` (`model` when it has none).
pub fn model_name(out: &Path) -> String {
    out.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model")
        .to_string()
}

/// The source revision this binary was built from (`git describe --always --dirty`, recorded by
/// build.rs at compile time), for the manifests: the code that trained a model, not whatever is
/// checked out when the binary runs.
pub fn source_revision() -> String {
    env!("NEUROSYM_SOURCE_REVISION").to_string()
}
