//! `ModelRegistry`: the models being served, swapped atomically as a whole [`Catalog`].
//!
//! Readers (the zenoh callbacks, the workers) take a snapshot with one wait-free `ArcSwap` load
//! and resolve names in it; the watcher, the only writer, builds a new catalog and stores it. A
//! worker keeps its snapshot for a whole batch, so a batch runs on the model it started with and
//! the old model is freed when its last batch ends.
//!
//! Names: the built-in `cv` is always served. The `default` key resolves to the model named
//! `default_model` (its file `<default_model>.safetensors`) when it is loaded, else to `cv`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arc_swap::ArcSwap;
use neurosym_core::fans::Fan;
use neurosym_core::qtc::{QtcConfig, QtcError, SceneLabeller};
use neurosym_nets::predictor::{CvPredictor, Predictor};
use neurosym_proto::{ModelInfo, ModelList, ModelRef, RejectedModel, keys};

use crate::config::ServeConfig;

/// Name of the built-in constant-velocity model.
pub const CV_MODEL: &str = "cv";

/// The built-in models: `cv` (CV-S) and the hand-made fans (`fan`, `speed-fan`), served with
/// every models folder so planners and `neurosym score` can compare against them.
pub const BUILT_IN_MODELS: [&str; 3] = [CV_MODEL, "fan", "speed-fan"];

/// One loaded model, ready to serve.
pub struct ServedModel {
    /// The predictor.
    pub predictor: Arc<dyn Predictor>,
    /// QTC settings for `include_interactions`: the model's own, or the default for models
    /// without QTC.
    pub qtc: QtcConfig,
    /// Labeller of [`ServedModel::qtc`], built once at load time.
    pub labeller: SceneLabeller,
    /// The file it was loaded from; `None` for `cv`.
    pub file: Option<PathBuf>,
    /// Seconds since the Unix epoch when it was loaded.
    pub loaded_at: f64,
    /// The file's manifest (or released checkpoint metadata) as JSON; `null` for `cv`.
    pub manifest: serde_json::Value,
}

impl std::fmt::Debug for ServedModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ServedModel")
            .field("spec", self.predictor.spec())
            .field("file", &self.file)
            .finish()
    }
}

impl ServedModel {
    /// Wraps a validated predictor.
    pub fn new(
        predictor: Arc<dyn Predictor>,
        file: Option<PathBuf>,
        manifest: serde_json::Value,
    ) -> Result<Self, QtcError> {
        let qtc = predictor.spec().qtc.unwrap_or_default();
        let labeller = SceneLabeller::new(&qtc)?;
        Ok(Self {
            predictor,
            qtc,
            labeller,
            file,
            loaded_at: unix_now(),
            manifest,
        })
    }

    /// The model's name (its file stem, or `cv`).
    pub fn name(&self) -> &str {
        &self.predictor.spec().name
    }

    /// Name and version, as echoed in forecasts.
    pub fn model_ref(&self) -> ModelRef {
        let spec = self.predictor.spec();
        ModelRef {
            name: spec.name.clone(),
            version: spec.version.clone(),
        }
    }
}

/// Seconds since the Unix epoch.
pub fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// An immutable view of what is served.
#[derive(Debug, Clone)]
pub struct Catalog {
    models: BTreeMap<String, Arc<ServedModel>>,
    default_model: String,
    rejected: BTreeMap<PathBuf, RejectedModel>,
}

impl Catalog {
    /// The model a predict key's name refers to (`default` is the alias described in the module
    /// docs).
    pub fn resolve(&self, name: &str) -> Option<&Arc<ServedModel>> {
        if name == keys::DEFAULT_MODEL {
            return self.models.get(self.default_target());
        }
        self.models.get(name)
    }

    /// The canonical name the `default` key serves now.
    pub fn default_target(&self) -> &str {
        if self.models.contains_key(&self.default_model) {
            &self.default_model
        } else {
            CV_MODEL
        }
    }

    /// Names of the loaded models, comma-separated (for error messages).
    pub fn names(&self) -> String {
        let mut names: Vec<&str> = self.models.keys().map(String::as_str).collect();
        if !self.models.contains_key(keys::DEFAULT_MODEL) {
            names.push(keys::DEFAULT_MODEL);
        }
        names.join(", ")
    }

    /// Number of loaded models (`default` counted only when it is a file of its own).
    pub fn len(&self) -> usize {
        self.models.len()
    }

    /// Whether a file is currently rejected.
    pub fn has_rejections(&self) -> bool {
        !self.rejected.is_empty()
    }

    /// Name and version of every model.
    pub fn model_refs(&self) -> Vec<ModelRef> {
        self.models.values().map(|m| m.model_ref()).collect()
    }

    /// The `neurosym/v1/models` reply.
    pub fn model_list(&self) -> ModelList {
        let target = self.default_target();
        let models = self
            .models
            .iter()
            .map(|(name, m)| {
                let spec = m.predictor.spec();
                let aliases = if name == target && name != keys::DEFAULT_MODEL {
                    vec![keys::DEFAULT_MODEL.to_string()]
                } else {
                    Vec::new()
                };
                ModelInfo {
                    name: name.clone(),
                    version: spec.version.clone(),
                    architecture: spec.architecture.name().to_string(),
                    file: m.file.as_ref().map(|f| f.display().to_string()),
                    loaded_at: m.loaded_at,
                    obs_len: u32::try_from(spec.obs_len).unwrap_or(u32::MAX),
                    pred_len: u32::try_from(spec.pred_len).unwrap_or(u32::MAX),
                    time_step: spec.time_step,
                    aliases,
                    manifest: m.manifest.clone(),
                    purpose: purpose(name, &m.manifest),
                }
            })
            .collect();
        ModelList::new(models, self.rejected.values().cloned().collect())
    }
}

/// What a planner should ask model `name` for: the manifest's `purpose`, or the built-in
/// models' own line.
fn purpose(name: &str, manifest: &serde_json::Value) -> Option<String> {
    let built_in = match name {
        CV_MODEL => Some("baseline: constant velocity (K = 1), CV-S with K > 1"),
        "fan" => Some("baseline: a fixed 20-sample fan, shared by every agent of a sample"),
        "speed-fan" => Some("baseline: constant velocity, speeds drawn per agent"),
        _ => None,
    };
    built_in
        .map(str::to_string)
        .or_else(|| manifest.get("purpose")?.as_str().map(str::to_string))
}

/// Plain constant velocity (0.4 s, 8 observed, 12 predicted) as a served model, for the tests
/// of the modules that prepare and label requests.
#[cfg(test)]
pub(crate) fn plain_cv_for_tests() -> ServedModel {
    ServedModel::new(
        Arc::new(CvPredictor::new(0.4, 8, 12)),
        None,
        serde_json::Value::Null,
    )
    .expect("default QTC settings are valid")
}

/// The served models. See the module docs.
#[derive(Debug)]
pub struct ModelRegistry {
    catalog: ArcSwap<Catalog>,
}

impl ModelRegistry {
    /// A registry serving only the built-in models (`cv` built from `cfg.cv`, and the fans at
    /// the same step, observation and horizon).
    pub fn new(cfg: &ServeConfig) -> Result<Self, QtcError> {
        let base = CvPredictor::new(cfg.cv.time_step, cfg.cv.obs_len, cfg.cv.horizon);
        let built_in = [
            base.clone().with_model(cfg.cv.spread()),
            base.clone().with_fan(Fan::Fixed),
            base.with_fan(Fan::Speed),
        ];
        let mut models = BTreeMap::new();
        for predictor in built_in {
            let name = predictor.spec().name.clone();
            let served = ServedModel::new(Arc::new(predictor), None, serde_json::Value::Null)?;
            models.insert(name, Arc::new(served));
        }
        let catalog = Catalog {
            models,
            default_model: cfg.default_model.clone(),
            rejected: BTreeMap::new(),
        };
        Ok(Self {
            catalog: ArcSwap::from_pointee(catalog),
        })
    }

    /// The current catalog (one wait-free load).
    pub fn snapshot(&self) -> Arc<Catalog> {
        self.catalog.load_full()
    }

    /// Why a file name cannot be a served model, if it cannot.
    pub fn reserved_name_reason(&self, name: &str) -> Option<String> {
        if !keys::valid_model_name(name) {
            return Some(format!(
                "`{name}` is not a valid model name (one key chunk without / * $ ? #)"
            ));
        }
        if BUILT_IN_MODELS.contains(&name) {
            return Some(format!("`{name}` is a built-in model; rename the file"));
        }
        let default_model = &self.catalog.load().default_model;
        if name == keys::DEFAULT_MODEL && default_model != keys::DEFAULT_MODEL {
            return Some(format!(
                "`{}` is the alias of the configured default model `{default_model}`; rename the file",
                keys::DEFAULT_MODEL
            ));
        }
        None
    }

    fn update(&self, change: impl Fn(&mut Catalog)) {
        self.catalog.rcu(|current| {
            let mut next = Catalog::clone(current);
            change(&mut next);
            next
        });
    }

    /// Serves `model` under its name, replacing a previous model of that name, and clears a
    /// rejection of its file.
    pub fn insert(&self, model: ServedModel) {
        let model = Arc::new(model);
        self.update(|c| {
            if let Some(file) = &model.file {
                c.rejected.remove(file);
            }
            c.models.insert(model.name().to_string(), model.clone());
        });
    }

    /// Stops serving `name` (never a built-in model).
    pub fn remove(&self, name: &str) {
        if !BUILT_IN_MODELS.contains(&name) {
            self.update(|c| {
                c.models.remove(name);
            });
        }
    }

    /// Records that `file` was rejected; a model already serving under its name is kept.
    pub fn reject(&self, file: &Path, reason: &str) {
        let entry = RejectedModel {
            file: file.display().to_string(),
            reason: reason.to_string(),
            at: unix_now(),
        };
        self.update(|c| {
            c.rejected.insert(file.to_path_buf(), entry.clone());
        });
    }

    /// Forgets a rejection (the file was deleted).
    pub fn clear_rejection(&self, file: &Path) {
        if self.catalog.load().rejected.contains_key(file) {
            self.update(|c| {
                c.rejected.remove(file);
            });
        }
    }
}
