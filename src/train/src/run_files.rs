//! The files of a training run: the run directory, its appended `train.log`, the checkpoint path,
//! the resume checks, `--stop-after`, and the probe file the final model is evaluated through.

use std::collections::HashMap;
use std::fs::File;
use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, bail, ensure};
use candle_core::Tensor;
use neurosym_nets::model_file::{Manifest, write_model_file};

use crate::run_args::RunArgs;

/// The files of a run: its directory, its checkpoint path and its (appended) log.
pub(crate) struct RunFiles {
    /// The run directory (`--run-dir`, default `<out>.run/`).
    dir: PathBuf,
    /// `<dir>/checkpoint.safetensors`.
    pub(crate) checkpoint: PathBuf,
    /// `<dir>/train.log`, opened for appending.
    pub(crate) log: File,
}

impl RunFiles {
    /// Creates the run directory and the model file's parent, and opens the log.
    pub(crate) fn open(args: &RunArgs) -> Result<Self> {
        let dir = args.run_dir.clone().unwrap_or_else(|| {
            let mut d = args.out.as_os_str().to_owned();
            d.push(".run");
            PathBuf::from(d)
        });
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)?;
        }
        let checkpoint = dir.join("checkpoint.safetensors");
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(dir.join("train.log"))?;
        Ok(Self {
            dir,
            checkpoint,
            log,
        })
    }

    /// Whether this run continues its checkpoint: true with `--resume` and a checkpoint, false
    /// without a checkpoint; a checkpoint without `--resume` is an error.
    pub(crate) fn resuming(&self, args: &RunArgs) -> Result<bool> {
        if args.resume && self.checkpoint.exists() {
            Ok(true)
        } else if self.checkpoint.exists() {
            bail!(
                "{} exists: pass --resume to continue it, or remove the run directory",
                self.checkpoint.display()
            );
        } else {
            Ok(false)
        }
    }

    /// Refuses to resume a checkpoint made with other run arguments.
    pub(crate) fn ensure_same_args(
        &self,
        saved: &serde_json::Value,
        now: &serde_json::Value,
    ) -> Result<()> {
        ensure!(
            saved == now,
            "checkpoint {} was made with other arguments; refusing to resume (saved: {}, now: {})",
            self.checkpoint.display(),
            saved,
            now
        );
        Ok(())
    }

    /// After the checkpoint of `iteration`: ends the run (as if killed) when `--stop-after` names
    /// this iteration.
    pub(crate) fn stop_if_asked(
        &mut self,
        args: &RunArgs,
        iteration: u64,
        bar: &indicatif::ProgressBar,
    ) -> Result<()> {
        if args.stop_after == Some(iteration) {
            bar.abandon();
            writeln!(
                self.log,
                "stopped after iteration {iteration} (--stop-after)"
            )?;
            bail!(
                "stopped after iteration {iteration} as requested (--stop-after); resume with --resume"
            );
        }
        Ok(())
    }

    /// The bytes of `manifest` + `tensors` as a model file, written to a probe file in the run
    /// directory and read back (the probe is removed).
    pub(crate) fn probe_model_file(
        &self,
        manifest: &Manifest,
        tensors: &HashMap<String, Tensor>,
    ) -> Result<Vec<u8>> {
        let probe = self.dir.join("final-probe.safetensors");
        write_model_file(&probe, manifest, tensors)?;
        let bytes = std::fs::read(&probe)?;
        std::fs::remove_file(&probe)?;
        Ok(bytes)
    }
}
