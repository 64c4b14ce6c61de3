//! `ModelList`: the reply of `neurosym/v1/models`, the loaded models and the rejected files.
//!
//! JSON-only: [`ModelInfo::manifest`] is free-form JSON (`serde_json::Value`), which bincode
//! cannot decode. The server answers this query in JSON whatever the request's encoding.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::message::{PROTOCOL_VERSION, default_version, impl_message};

/// The models a server serves, and the model files it refused. JSON-only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ModelList {
    /// Protocol version; 1.
    #[serde(default = "default_version")]
    pub version: u32,
    /// Loaded models, each answering `neurosym/v1/predict/<name>` (and its aliases).
    #[serde(default)]
    pub models: Vec<ModelInfo>,
    /// Model files that failed to load or validate; the previous model of that name, if any,
    /// keeps serving.
    #[serde(default)]
    pub rejected: Vec<RejectedModel>,
}

impl ModelList {
    /// A version-1 list.
    pub fn new(models: Vec<ModelInfo>, rejected: Vec<RejectedModel>) -> Self {
        Self {
            version: PROTOCOL_VERSION,
            models,
            rejected,
        }
    }
}

impl_message!(ModelList, "model_list", bincode: false);

/// One loaded model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ModelInfo {
    /// Name used in the predict key.
    pub name: String,
    /// Version string from the manifest.
    pub version: String,
    /// Architecture, for example `"neurosym-sgan"` or `"cv"`.
    pub architecture: String,
    /// File the model was loaded from; `None` for built-in models such as `cv`.
    #[serde(default)]
    pub file: Option<String>,
    /// When it was loaded, in seconds since the Unix epoch.
    pub loaded_at: f64,
    /// Observed steps the model reads.
    pub obs_len: u32,
    /// Steps the model predicts by default.
    pub pred_len: u32,
    /// Seconds per step.
    pub time_step: f64,
    /// Other names the model answers to, for example `"default"`.
    #[serde(default)]
    pub aliases: Vec<String>,
    /// The model file's JSON manifest, as stored in the file (`null` for built-in models).
    #[serde(default)]
    pub manifest: serde_json::Value,
    /// What to ask this model for (the manifest's `purpose`; a line for the built-in models),
    /// `null` when its file says nothing.
    #[serde(default)]
    pub purpose: Option<String>,
}

/// A model file the server refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct RejectedModel {
    /// The file's path.
    pub file: String,
    /// Why it was refused.
    pub reason: String,
    /// When, in seconds since the Unix epoch.
    pub at: f64,
}
