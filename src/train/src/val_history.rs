//! The validation history a model file records: `training.recipe.val_history` in its manifest, one
//! record per validation (the trainer's `train.log` lines), read as (iteration, val ADE, val FDE)
//! points for `neurosym-train curves`.
//!
//! SGAN-family records hold the one-sample `ade`/`fde` and, for `--keep best-val` runs, the
//! best-of-K `ade_k`/`fde_k` (scene protocol, the early-stopping criterion). DA-RNN records hold
//! `val.ade`/`val.fde` of its one deterministic forecast, which is also its best of K.

use std::path::Path;

use clap::ValueEnum;
use neurosym_nets::model_file::{MANIFEST_KEY, ModelFileError, read_metadata};
use serde::Deserialize;

/// Which validation ADE/FDE a curve shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CurveMetric {
    /// Best of K (`ade_k`/`fde_k`, scene protocol; DA-RNN: its one forecast).
    BestOfK,
    /// One sample (`ade`/`fde`, Social GAN's `check_accuracy`; DA-RNN: its one forecast).
    OneSample,
}

/// One validation: iterations done and the chosen val ADE/FDE (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValPoint {
    /// Iterations done.
    pub iteration: u64,
    /// Validation ADE, metres.
    pub ade: f64,
    /// Validation FDE, metres.
    pub fde: f64,
}

/// Why a model file's history could not be read.
#[derive(Debug, thiserror::Error)]
pub enum HistoryError {
    /// The file is not a readable model file (the reason is the source).
    #[error("not a readable model file")]
    ModelFile(#[from] ModelFileError),
    /// The manifest is not JSON.
    #[error("malformed manifest: {0}")]
    BadManifest(String),
    /// No `training.recipe.val_history` array.
    #[error("the manifest records no validation history (training.recipe.val_history)")]
    NoHistory,
    /// A record that is neither an SGAN-family nor a DA-RNN record.
    #[error("validation record {index}: {reason}")]
    BadRecord {
        /// Its position in the history.
        index: usize,
        /// The reason.
        reason: String,
    },
    /// `--metric best-of-k` on a record without best-of-K numbers.
    #[error(
        "validation record {index} (iteration {iteration}) has no best-of-K ADE/FDE \
         (ade_k/fde_k: the run did not use --keep best-val); use --metric one-sample"
    )]
    NoBestOfK {
        /// Its position in the history.
        index: usize,
        /// Its iteration.
        iteration: u64,
    },
}

/// A record of either family (the fields each has).
#[derive(Debug, Deserialize)]
struct Record {
    iteration: u64,
    ade: Option<f64>,
    fde: Option<f64>,
    ade_k: Option<f64>,
    fde_k: Option<f64>,
    val: Option<Deterministic>,
}

/// DA-RNN's validation metrics (the fields used).
#[derive(Debug, Deserialize)]
struct Deterministic {
    ade: f64,
    fde: f64,
}

/// Reads the validation history of the model file at `path`.
pub fn read_history(path: &Path, metric: CurveMetric) -> Result<Vec<ValPoint>, HistoryError> {
    let bytes = std::fs::read(path).map_err(|reason| ModelFileError::Io {
        path: path.to_path_buf(),
        reason,
    })?;
    let meta = read_metadata(&bytes)?;
    let json = meta
        .get(MANIFEST_KEY)
        .ok_or(ModelFileError::MissingManifest)?;
    let manifest: serde_json::Value =
        serde_json::from_str(json).map_err(|e| HistoryError::BadManifest(e.to_string()))?;
    history_from_manifest(&manifest, metric)
}

/// The validation history of a manifest (JSON), in recorded order.
pub fn history_from_manifest(
    manifest: &serde_json::Value,
    metric: CurveMetric,
) -> Result<Vec<ValPoint>, HistoryError> {
    let records = manifest
        .pointer("/training/recipe/val_history")
        .and_then(serde_json::Value::as_array)
        .filter(|r| !r.is_empty())
        .ok_or(HistoryError::NoHistory)?;
    records
        .iter()
        .enumerate()
        .map(|(index, r)| {
            let rec = Record::deserialize(r).map_err(|e| HistoryError::BadRecord {
                index,
                reason: e.to_string(),
            })?;
            point(index, &rec, metric)
        })
        .collect()
}

/// The point of one record.
fn point(index: usize, r: &Record, metric: CurveMetric) -> Result<ValPoint, HistoryError> {
    let (ade, fde) = match (&r.val, metric) {
        (Some(v), _) => (Some(v.ade), Some(v.fde)),
        (None, CurveMetric::OneSample) => (r.ade, r.fde),
        (None, CurveMetric::BestOfK) => match (r.ade_k, r.fde_k) {
            (Some(a), Some(f)) => (Some(a), Some(f)),
            _ => {
                return Err(HistoryError::NoBestOfK {
                    index,
                    iteration: r.iteration,
                });
            }
        },
    };
    match (ade, fde) {
        (Some(ade), Some(fde)) if ade.is_finite() && fde.is_finite() => Ok(ValPoint {
            iteration: r.iteration,
            ade,
            fde,
        }),
        _ => Err(HistoryError::BadRecord {
            index,
            reason: "no finite ADE and FDE (neither `ade`/`fde` nor `val`)".into(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn manifest(history: serde_json::Value) -> serde_json::Value {
        json!({ "training": { "recipe": { "g_lr": 1e-3, "val_history": history } } })
    }

    #[test]
    fn reads_sgan_records_by_metric() -> Result<(), HistoryError> {
        let m = manifest(json!([
            { "iteration": 100, "ade": 0.7, "fde": 1.5, "d_loss": 0.0, "g_l2": 1.4, "g_adv": 0.0,
              "ade_k": 0.44, "fde_k": 0.95 },
            { "iteration": 200, "ade": 0.6, "fde": 1.3, "d_loss": 0.0, "g_l2": 1.1, "g_adv": 0.0,
              "ade_k": 0.41, "fde_k": 0.86 },
        ]));
        let best = history_from_manifest(&m, CurveMetric::BestOfK)?;
        assert_eq!(
            best,
            vec![
                ValPoint {
                    iteration: 100,
                    ade: 0.44,
                    fde: 0.95
                },
                ValPoint {
                    iteration: 200,
                    ade: 0.41,
                    fde: 0.86
                },
            ]
        );
        let one = history_from_manifest(&m, CurveMetric::OneSample)?;
        assert_eq!(
            one[1],
            ValPoint {
                iteration: 200,
                ade: 0.6,
                fde: 1.3
            }
        );
        Ok(())
    }

    #[test]
    fn reads_darnn_records_under_either_metric() -> Result<(), HistoryError> {
        let m = manifest(json!([
            { "iteration": 50, "epoch": 1, "lr": 1e-3, "train_loss": 0.2,
              "val": { "rmse": 0.3, "mae": 0.2, "ade": 0.35, "fde": 0.6, "n_windows": 90 } },
        ]));
        for metric in [CurveMetric::BestOfK, CurveMetric::OneSample] {
            let h = history_from_manifest(&m, metric)?;
            assert_eq!(
                h,
                vec![ValPoint {
                    iteration: 50,
                    ade: 0.35,
                    fde: 0.6
                }]
            );
        }
        Ok(())
    }

    #[test]
    fn refuses_missing_history_and_missing_best_of_k() {
        let none = json!({ "training": { "recipe": {} } });
        assert!(matches!(
            history_from_manifest(&none, CurveMetric::OneSample),
            Err(HistoryError::NoHistory)
        ));
        let untrained = json!({ "training": null });
        assert!(matches!(
            history_from_manifest(&untrained, CurveMetric::OneSample),
            Err(HistoryError::NoHistory)
        ));
        let one_sample_only = manifest(json!([{ "iteration": 100, "ade": 0.7, "fde": 1.5 }]));
        assert!(matches!(
            history_from_manifest(&one_sample_only, CurveMetric::BestOfK),
            Err(HistoryError::NoBestOfK {
                index: 0,
                iteration: 100
            })
        ));
        let broken = manifest(json!([{ "ade": 0.7, "fde": 1.5 }]));
        assert!(matches!(
            history_from_manifest(&broken, CurveMetric::OneSample),
            Err(HistoryError::BadRecord { index: 0, .. })
        ));
    }

    #[test]
    fn reads_the_history_of_a_model_file() -> Result<(), Box<dyn std::error::Error>> {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("m.safetensors");
        let m = manifest(json!([{ "iteration": 100, "ade": 0.7, "fde": 1.5 }]));
        let meta = [(MANIFEST_KEY.to_string(), m.to_string())]
            .into_iter()
            .collect();
        let no_tensors: Vec<(String, safetensors::tensor::TensorView)> = Vec::new();
        safetensors::serialize_to_file(no_tensors, Some(meta), &path)?;
        let h = read_history(&path, CurveMetric::OneSample)?;
        assert_eq!(
            h,
            vec![ValPoint {
                iteration: 100,
                ade: 0.7,
                fde: 1.5
            }]
        );
        let missing = read_history(&dir.path().join("nope.safetensors"), CurveMetric::OneSample);
        assert!(matches!(
            missing,
            Err(HistoryError::ModelFile(ModelFileError::Io { .. }))
        ));
        Ok(())
    }
}
