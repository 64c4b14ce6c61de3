//! Model files: one `.safetensors` file per model, self-describing through a JSON manifest stored
//! in the safetensors header's `__metadata__` under [`MANIFEST_KEY`].
//!
//! Writers go through [`write_model_file`], which writes `NAME.safetensors.tmp`, syncs it and renames
//! it over the target, so that a reader (the server's watcher) sees a whole file or none. Readers
//! go through [`read_model_file`], which refuses truncated or corrupt files, a missing or malformed
//! manifest, and unknown format versions with a typed [`ModelFileError`].

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};
use neurosym_core::metrics::MetricSummary;
use neurosym_core::qtc::QtcConfig;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::predictor::{Architecture, ModelSpec};

/// The `__metadata__` key that holds the manifest JSON.
pub const MANIFEST_KEY: &str = "neurosym.manifest";

/// The manifest format this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// How the NeuroSyM weights are produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AlphaMode {
    /// alpha = 1 / N(s) of the QTC state (spec §3).
    #[default]
    Cnd,
    /// Every neighbour weight at t ≥ 1 is one constant (the ablation, spec §7.2).
    Constant,
    /// alpha ≡ 1.
    None,
}

/// QTC settings of a model that consumes alpha.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QtcSettings {
    /// Calculus, threshold, rules.
    pub config: QtcConfig,
    /// How weights are made from the states.
    pub alpha_mode: AlphaMode,
    /// The constant of [`AlphaMode::Constant`].
    pub alpha_constant: Option<f32>,
}

/// How a model was trained.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct TrainingInfo {
    /// Datasets and splits, e.g. `eth_ucy/zara1 (leave-one-out: train on the other four)`.
    pub data: String,
    /// Scenes whose train splits were used.
    pub train_scenes: Vec<String>,
    /// Training windows.
    pub train_windows: usize,
    /// Seed of the run.
    pub seed: u64,
    /// Iterations run (one D step + one G step each).
    pub iterations: u64,
    /// Scenes per batch.
    pub batch_size: usize,
    /// Wall-clock seconds of training.
    pub seconds: f64,
    /// Any further recipe settings (learning rates, clipping, best_k, …).
    pub recipe: BTreeMap<String, serde_json::Value>,
}

/// The JSON manifest of a model file (architecture.md, "Model file").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`FORMAT_VERSION`] at writing time.
    pub format_version: u32,
    /// Model name (informative; the server names a model after its file stem).
    pub name: String,
    /// Version string, unique per produced file (creation time and seed).
    pub version: String,
    /// Model family.
    pub architecture: Architecture,
    /// The architecture's configuration (e.g. `SganConfig`), as JSON.
    pub config: serde_json::Value,
    /// Seconds per step.
    pub time_step: f64,
    /// Observed frames.
    pub obs_len: usize,
    /// Predicted steps.
    pub pred_len: usize,
    /// QTC settings, for models that consume alpha.
    pub qtc: Option<QtcSettings>,
    /// Training provenance.
    #[serde(default)]
    pub training: Option<TrainingInfo>,
    /// Metrics measured at the end of training, e.g. `val`, `test` (best-of-20, scene protocol).
    #[serde(default)]
    pub metrics: BTreeMap<String, MetricSummary>,
    /// Creation time, seconds since the Unix epoch.
    pub created_at: f64,
    /// `git describe` of the source tree that produced the file, or `unknown`.
    #[serde(default)]
    pub source_revision: String,
    /// What a planner should ask this model for (e.g. per-person modes, or joint samples), shown
    /// by `neurosym models`; set by `neurosym-train annotate`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub purpose: Option<String>,
}

impl Manifest {
    /// The architecture's configuration, parsed, with the window lengths `lengths` reads from it
    /// (observed, predicted) checked against the manifest's own.
    pub fn config_checked<C: DeserializeOwned>(
        &self,
        lengths: impl FnOnce(&C) -> (usize, usize),
    ) -> Result<C, ModelFileError> {
        let cfg: C = serde_json::from_value(self.config.clone())
            .map_err(|e| ModelFileError::BadManifest(format!("config: {e}")))?;
        let (obs_len, pred_len) = lengths(&cfg);
        if (obs_len, pred_len) != (self.obs_len, self.pred_len) {
            return Err(ModelFileError::Incompatible(format!(
                "manifest obs/pred {}/{} disagree with config {obs_len}/{pred_len}",
                self.obs_len, self.pred_len
            )));
        }
        Ok(cfg)
    }

    /// The spec of the model this manifest describes, served as `name` up to the horizon it was
    /// trained for.
    pub fn spec(&self, name: &str, qtc: Option<QtcConfig>, uses_static_objects: bool) -> ModelSpec {
        ModelSpec {
            name: name.to_string(),
            version: self.version.clone(),
            architecture: self.architecture,
            obs_len: self.obs_len,
            pred_len: self.pred_len,
            max_horizon: self.pred_len,
            time_step: self.time_step,
            qtc,
            uses_static_objects,
        }
    }
}

/// Why a model file was refused.
#[derive(Debug, thiserror::Error)]
pub enum ModelFileError {
    /// The file could not be read or written.
    #[error("{}: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The reason.
        reason: std::io::Error,
    },
    /// Not a valid safetensors file (truncated, corrupt header, bad offsets).
    #[error("not a valid safetensors file: {0}")]
    Corrupt(String),
    /// The header has no manifest.
    #[error("no `{MANIFEST_KEY}` entry in the safetensors metadata (not a neurosym model file)")]
    MissingManifest,
    /// The manifest is not valid JSON for this format.
    #[error("malformed manifest: {0}")]
    BadManifest(String),
    /// The file was written by a newer or older, incompatible format.
    #[error("manifest format_version {found} is not supported (this build reads {FORMAT_VERSION})")]
    UnsupportedFormat {
        /// The version found.
        found: u32,
    },
    /// The tensors do not fit the architecture (missing tensor, wrong shape, unsupported config).
    #[error("incompatible model: {0}")]
    Incompatible(String),
}

/// Writes a model file atomically: `<path>.tmp`, fsync, rename.
pub fn write_model_file(
    path: &Path,
    manifest: &Manifest,
    tensors: &HashMap<String, Tensor>,
) -> Result<(), ModelFileError> {
    write_atomically(path, &model_file_bytes(manifest, tensors)?)
}

/// The bytes of a model file (what [`write_model_file`] writes).
pub fn model_file_bytes(
    manifest: &Manifest,
    tensors: &HashMap<String, Tensor>,
) -> Result<Vec<u8>, ModelFileError> {
    let json =
        serde_json::to_string(manifest).map_err(|e| ModelFileError::BadManifest(e.to_string()))?;
    let metadata = HashMap::from([(MANIFEST_KEY.to_string(), json)]);
    serialize_sorted(tensors, metadata)
}

/// The safetensors bytes of `tensors` in name order (so equal contents give equal files), with
/// `metadata` in the header.
pub fn serialize_sorted(
    tensors: &HashMap<String, Tensor>,
    metadata: HashMap<String, String>,
) -> Result<Vec<u8>, ModelFileError> {
    let mut names: Vec<&String> = tensors.keys().collect();
    names.sort();
    let data: Vec<(&str, &Tensor)> = names
        .into_iter()
        .map(|n| (n.as_str(), &tensors[n]))
        .collect();
    safetensors::serialize(data, Some(metadata)).map_err(|e| ModelFileError::Corrupt(e.to_string()))
}

/// Writes `bytes` to `<path>.tmp`, syncs, and renames it to `path`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ModelFileError> {
    use std::io::Write;
    let io = |reason| ModelFileError::Io {
        path: path.to_path_buf(),
        reason,
    };
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    {
        let mut f = std::fs::File::create(&tmp).map_err(io)?;
        f.write_all(bytes).map_err(io)?;
        f.sync_all().map_err(io)?;
    }
    std::fs::rename(&tmp, path).map_err(io)
}

/// A parsed model file.
#[derive(Debug)]
pub struct ModelFile {
    /// The manifest.
    pub manifest: Manifest,
    /// The tensors by name, on the CPU.
    pub tensors: HashMap<String, Tensor>,
}

/// Reads the safetensors header metadata of `bytes` (no tensor data is touched).
pub fn read_metadata(bytes: &[u8]) -> Result<HashMap<String, String>, ModelFileError> {
    let (_, meta) = safetensors::SafeTensors::read_metadata(bytes)
        .map_err(|e| ModelFileError::Corrupt(e.to_string()))?;
    Ok(meta.metadata().clone().unwrap_or_default())
}

/// Parses a model file from its bytes.
pub fn parse_model_file(bytes: &[u8]) -> Result<ModelFile, ModelFileError> {
    let meta = read_metadata(bytes)?;
    let json = meta
        .get(MANIFEST_KEY)
        .ok_or(ModelFileError::MissingManifest)?;
    // Check the version before the full schema so an old/new file gets the right message.
    let raw: serde_json::Value =
        serde_json::from_str(json).map_err(|e| ModelFileError::BadManifest(e.to_string()))?;
    let found = raw
        .get("format_version")
        .and_then(serde_json::Value::as_u64)
        .unwrap_or(0) as u32;
    if found != FORMAT_VERSION {
        return Err(ModelFileError::UnsupportedFormat { found });
    }
    let manifest: Manifest =
        serde_json::from_value(raw).map_err(|e| ModelFileError::BadManifest(e.to_string()))?;
    // SafeTensors::deserialize validates offsets and sizes against the buffer.
    let st = safetensors::SafeTensors::deserialize(bytes)
        .map_err(|e| ModelFileError::Corrupt(e.to_string()))?;
    let mut tensors = HashMap::new();
    for (name, view) in st.tensors() {
        let t = candle_core::safetensors::Load::load(&view, &Device::Cpu)
            .map_err(|e| ModelFileError::Corrupt(format!("tensor {name}: {e}")))?;
        tensors.insert(name, t);
    }
    Ok(ModelFile { manifest, tensors })
}

/// Reads and parses a model file.
pub fn read_model_file(path: &Path) -> Result<ModelFile, ModelFileError> {
    let bytes = std::fs::read(path).map_err(|reason| ModelFileError::Io {
        path: path.to_path_buf(),
        reason,
    })?;
    parse_model_file(&bytes)
}

/// Seconds since the Unix epoch, now.
pub fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest() -> Manifest {
        Manifest {
            format_version: FORMAT_VERSION,
            name: "m".into(),
            version: "v1".into(),
            architecture: Architecture::Sgan,
            config: serde_json::json!({"obs_len": 8}),
            time_step: 0.4,
            obs_len: 8,
            pred_len: 12,
            qtc: None,
            training: None,
            metrics: BTreeMap::new(),
            created_at: 1.0,
            source_revision: "test".into(),
            purpose: None,
        }
    }

    /// The OS reason is in the message, once: not also the error's source, which error
    /// reporters (anyhow's `{:#}`) would print a second time.
    #[test]
    fn a_missing_file_names_the_path_and_the_reason_once() {
        let path = Path::new("/nonexistent/neurosym/missing.safetensors");
        let err = read_model_file(path).expect_err("a missing file");
        let msg = err.to_string();
        assert!(msg.starts_with(path.to_str().expect("utf-8")), "{msg}");
        assert_eq!(msg.matches("os error").count(), 1, "{msg}");
        assert!(std::error::Error::source(&err).is_none(), "{msg}");
    }

    #[test]
    fn write_then_read_round_trips() -> Result<(), Box<dyn std::error::Error>> {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("m.safetensors");
        let t = Tensor::new(&[[1f32, 2.0], [3.0, 4.0]], &Device::Cpu)?;
        write_model_file(
            &path,
            &manifest(),
            &HashMap::from([("a.weight".to_string(), t)]),
        )?;
        assert!(!dir.path().join("m.safetensors.tmp").exists());
        let f = read_model_file(&path)?;
        assert_eq!(f.manifest, manifest());
        assert_eq!(
            f.tensors["a.weight"].to_vec2::<f32>()?,
            vec![vec![1.0, 2.0], vec![3.0, 4.0]]
        );
        Ok(())
    }

    #[test]
    fn corrupt_truncated_and_foreign_files_are_refused() -> Result<(), Box<dyn std::error::Error>> {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("m.safetensors");
        let t = Tensor::zeros((64, 64), candle_core::DType::F32, &Device::Cpu)?;
        write_model_file(
            &path,
            &manifest(),
            &HashMap::from([("w".to_string(), t.clone())]),
        )?;
        let bytes = std::fs::read(&path)?;
        for cut in [0, 4, 8, 50, bytes.len() / 2, bytes.len() - 1] {
            let e = parse_model_file(&bytes[..cut]).expect_err("truncated");
            assert!(matches!(e, ModelFileError::Corrupt(_)), "cut {cut}: {e}");
        }
        assert!(matches!(
            parse_model_file(b"garbage, not a model"),
            Err(ModelFileError::Corrupt(_))
        ));
        // A valid safetensors file without our manifest.
        let plain = safetensors::serialize([("w", &t)], None)?;
        assert!(matches!(
            parse_model_file(&plain),
            Err(ModelFileError::MissingManifest)
        ));
        // A manifest from the future.
        let mut m = serde_json::to_value(manifest())?;
        m["format_version"] = 99.into();
        let meta = HashMap::from([(MANIFEST_KEY.to_string(), m.to_string())]);
        let future = safetensors::serialize([("w", &t)], Some(meta))?;
        assert!(matches!(
            parse_model_file(&future),
            Err(ModelFileError::UnsupportedFormat { found: 99 })
        ));
        let meta = HashMap::from([(MANIFEST_KEY.to_string(), "{not json".to_string())]);
        let bad = safetensors::serialize([("w", &t)], Some(meta))?;
        assert!(matches!(
            parse_model_file(&bad),
            Err(ModelFileError::BadManifest(_))
        ));
        Ok(())
    }
}
