//! Checkpoint files: safetensors with the run state as JSON metadata under one key per model
//! family, the metadata every run has ([`CheckpointMeta`]), and the helpers that move candle
//! variables in and out of named tensor maps.
//!
//! Which tensors a checkpoint holds, under which prefixes, is each trainable's business (its
//! `Trainable::state`); this module only writes and reads the file.

use std::collections::HashMap;
use std::path::Path;

use anyhow::{Context, Result};
use candle_core::{Device, Tensor, Var};
use candle_nn::VarMap;
use neurosym_nets::model_file::{serialize_sorted, write_atomically};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::batch::Loader;

/// The JSON metadata of a checkpoint: what the run loop keeps, with the model family's own part
/// (`family`, e.g. optimiser step counts) inlined after the loader.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct CheckpointMeta<M, R> {
    /// The run's arguments; `--resume` refuses a checkpoint whose arguments differ.
    pub(crate) args: serde_json::Value,
    /// Iterations done.
    pub(crate) iteration: u64,
    /// The training RNG's state after them.
    pub(crate) rng: [u64; 4],
    /// The batch loader (permutation and position).
    pub(crate) loader: Loader,
    /// The family's own metadata.
    #[serde(flatten)]
    pub(crate) family: M,
    /// Every validation record so far.
    pub(crate) history: Vec<R>,
    /// Wall seconds so far, across resumes.
    pub(crate) elapsed_s: f64,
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
    let meta: M = serde_json::from_str(&json)
        .with_context(|| format!("checkpoint {} metadata", path.display()))?;
    let tensors = candle_core::safetensors::load_buffer(&bytes, &Device::Cpu)?;
    Ok((meta, tensors))
}
