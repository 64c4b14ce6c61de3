//! The best validated generator of a `--keep best-val` run: which validation it was, and its
//! tensors in the checkpoint (`best.<name>`), so a resumed run keeps it.

use std::collections::HashMap;

use anyhow::{Context, Result};
use candle_core::Tensor;
use serde::{Deserialize, Serialize};

/// The best validation so far.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BestState {
    /// Iterations done at that validation.
    pub iteration: u64,
    /// Its best-of-K validation ADE (m), scene protocol.
    pub ade: f64,
    /// Its best-of-K validation FDE (m).
    pub fde: f64,
}

impl BestState {
    /// The best generator's tensors from a checkpoint's `best.*` entries, one for every name of
    /// `like` (the current generator's tensors).
    pub fn restore(
        &self,
        checkpoint: &HashMap<String, Tensor>,
        like: &HashMap<String, Tensor>,
    ) -> Result<HashMap<String, Tensor>> {
        like.keys()
            .map(|k| {
                let t = checkpoint
                    .get(&format!("best.{k}"))
                    .with_context(|| format!("checkpoint without best.{k}"))?;
                Ok((k.clone(), t.copy()?))
            })
            .collect()
    }
}
