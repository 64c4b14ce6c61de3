//! The run plumbing the SGAN and DA-RNN trainers share: the run directory and its log, checkpoint
//! files (safetensors with the run state as JSON metadata under one key), the resume checks, the
//! progress bar, the wall clock across resumes, `--stop-after`, and the final probe of the model
//! file.
//!
//! What a checkpoint holds (which tensors, under which prefixes, and the metadata struct) stays
//! with each trainer; this module only writes and reads the file.

use std::collections::HashMap;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail, ensure};
use candle_core::{Device, Tensor, Var};
use candle_nn::VarMap;
use neurosym_nets::model_file::{Manifest, serialize_sorted, write_atomically, write_model_file};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::trainer::TrainArgs;

/// The files of a run: its directory, its checkpoint path and its (appended) log.
pub(crate) struct RunFiles {
    /// The run directory (`--run-dir`, default `<out>.run/`).
    pub(crate) dir: PathBuf,
    /// `<dir>/checkpoint.safetensors`.
    pub(crate) checkpoint: PathBuf,
    /// `<dir>/train.log`, opened for appending.
    pub(crate) log: File,
}

impl RunFiles {
    /// Creates the run directory and the model file's parent, and opens the log.
    pub(crate) fn open(args: &TrainArgs) -> Result<Self> {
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
    pub(crate) fn resuming(&self, args: &TrainArgs) -> Result<bool> {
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
        args: &TrainArgs,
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

    /// Ends the training loop: finishes the bar and logs the iterations and the total wall time
    /// (seconds per iteration with `decimals` decimals); returns the total seconds.
    pub(crate) fn finish(
        &mut self,
        bar: &indicatif::ProgressBar,
        clock: &WallClock,
        iterations: u64,
        decimals: usize,
    ) -> Result<f64> {
        bar.finish();
        let seconds = clock.seconds();
        writeln!(
            self.log,
            "trained {iterations} iterations in {seconds:.1} s ({:.decimals$} s/iteration)",
            seconds / iterations as f64
        )?;
        Ok(seconds)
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

/// Whether a periodic action (validation, checkpoint) every `every` iterations is due after
/// `iteration` of `iterations`: on every multiple of `every` and at the last iteration.
pub(crate) fn due(iteration: u64, every: u64, iterations: u64) -> bool {
    iteration.is_multiple_of(every) || iteration == iterations
}

/// The training progress bar (hidden with `--quiet`), at `position` of `iterations`.
pub(crate) fn progress_bar(
    args: &TrainArgs,
    iterations: u64,
    position: u64,
) -> indicatif::ProgressBar {
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(iterations)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} {per_sec} ETA {eta} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_position(position);
    bar
}

/// Wall time of a run across resumes: the seconds of earlier sessions plus this one's.
pub(crate) struct WallClock {
    started: Instant,
    base_s: f64,
}

impl WallClock {
    /// Starts now, after `base_s` seconds of earlier sessions.
    pub(crate) fn start(base_s: f64) -> Self {
        Self {
            started: Instant::now(),
            base_s,
        }
    }

    /// Seconds in total so far.
    pub(crate) fn seconds(&self) -> f64 {
        self.base_s + self.started.elapsed().as_secs_f64()
    }
}

/// The variables of `varmap` whose names start with `prefix`, in name order.
pub(crate) fn named_vars(varmap: &VarMap, prefix: &str) -> Result<Vec<(String, Var)>> {
    let data = varmap
        .data()
        .lock()
        .map_err(|_| anyhow::anyhow!("varmap lock poisoned"))?;
    let mut v: Vec<(String, Var)> = data
        .iter()
        .filter(|(k, _)| k.starts_with(prefix))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(v)
}

/// The variables' tensors under their names with `prefix` in front.
pub(crate) fn tensors_with_prefix(vars: &[(String, Var)], prefix: &str) -> HashMap<String, Tensor> {
    vars.iter()
        .map(|(n, v)| (format!("{prefix}{n}"), v.as_tensor().clone()))
        .collect()
}

/// Writes a checkpoint atomically: `tensors` in name order and `meta` as JSON under the metadata
/// key `key`.
pub(crate) fn write_checkpoint<M: Serialize>(
    path: &Path,
    key: &str,
    tensors: &HashMap<String, Tensor>,
    meta: &M,
) -> Result<()> {
    let json = serde_json::to_string(meta)?;
    let bytes = serialize_sorted(tensors, HashMap::from([(key.to_string(), json)]))?;
    write_atomically(path, &bytes)?;
    Ok(())
}

/// Reads a checkpoint written by [`write_checkpoint`] with the same `key`: its metadata and its
/// tensors.
pub(crate) fn read_checkpoint<M: DeserializeOwned>(
    path: &Path,
    key: &str,
) -> Result<(M, HashMap<String, Tensor>)> {
    let bytes =
        std::fs::read(path).with_context(|| format!("reading checkpoint {}", path.display()))?;
    let (_, header) = safetensors::SafeTensors::read_metadata(&bytes)?;
    let json = header
        .metadata()
        .as_ref()
        .and_then(|m| m.get(key))
        .with_context(|| format!("checkpoint has no {key} metadata"))?
        .clone();
    let meta: M = serde_json::from_str(&json)?;
    let tensors = candle_core::safetensors::load_buffer(&bytes, &Device::Cpu)?;
    Ok((meta, tensors))
}

/// Sets each variable to the checkpoint tensor of its name with `prefix` in front.
pub(crate) fn restore_vars(
    tensors: &HashMap<String, Tensor>,
    prefix: &str,
    vars: Vec<(String, Var)>,
) -> Result<()> {
    for (name, var) in vars {
        let t = tensors
            .get(&format!("{prefix}{name}"))
            .with_context(|| format!("checkpoint lacks {prefix}{name}"))?;
        var.set(t)?;
    }
    Ok(())
}

/// The model's name: the file stem of `--out` (`model` when it has none).
pub(crate) fn model_name(out: &Path) -> String {
    out.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model")
        .to_string()
}

/// The source revision this binary was built from (`git describe --always --dirty`, recorded by
/// build.rs at compile time), for the manifests: the code that trained a model, not whatever is
/// checked out when the binary runs.
pub(crate) fn source_revision() -> String {
    env!("NEUROSYM_SOURCE_REVISION").to_string()
}
