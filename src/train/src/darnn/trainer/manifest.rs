//! The model file's manifest of a finished DA-RNN run: architecture, configuration, QTC settings,
//! the café data it saw, and the training recipe with its validation history.

use std::collections::BTreeMap;

use anyhow::Result;
use neurosym_core::metrics::MetricSummary;
use neurosym_nets::model_file::{AlphaMode, FORMAT_VERSION, Manifest, QtcSettings, TrainingInfo};
use neurosym_nets::predictor::Architecture;

use super::super::args::DarnnLoss;
use super::super::{DarnnMetrics, JRDB_CAFE};
use super::{DarnnTrainer, ValRecord};
use crate::learner::{FinishedRun, source_revision};

impl DarnnTrainer {
    /// The manifest of the model file of `run` (no metrics yet).
    pub(super) fn manifest(&self, run: &FinishedRun<'_, ValRecord>) -> Result<Manifest> {
        let arch = self.args.arch.architecture();
        let qtc = (arch == Architecture::NeurosymDarnn).then_some(QtcSettings {
            config: self.qtc,
            alpha_mode: AlphaMode::Cnd,
            alpha_constant: None,
        });
        Ok(Manifest {
            format_version: FORMAT_VERSION,
            name: run.name.clone(),
            version: format!("{}-s{}", run.created_at as u64, self.args.run.seed),
            architecture: arch,
            config: serde_json::to_value(&self.cfg)?,
            time_step: neurosym_core::dataset::jrdb::JRDB_TIME_STEP,
            obs_len: self.cfg.obs_len,
            pred_len: self.cfg.pred_len,
            qtc,
            training: Some(TrainingInfo {
                data: format!(
                    "jrdb/bytes-cafe-2019-02-07_0 (2.5 Hz), {} centres, clusters radius {} m, n* {}, café objects",
                    self.data.centres, self.cfg.radius, self.cfg.n_star
                ),
                train_scenes: vec![JRDB_CAFE.to_string()],
                train_windows: self.data.splits.train.len(),
                seed: self.args.run.seed,
                iterations: run.iterations,
                batch_size: self.args.batch_size,
                seconds: run.seconds,
                recipe: self.recipe(run.history)?,
            }),
            metrics: BTreeMap::new(),
            created_at: run.created_at,
            source_revision: source_revision(),
            purpose: None,
        })
    }

    /// The manifest's training recipe, with the validation history.
    fn recipe(&self, history: &[ValRecord]) -> Result<BTreeMap<String, serde_json::Value>> {
        let a = &self.args;
        let mut recipe = BTreeMap::new();
        for (k, v) in [
            ("batch_size", serde_json::json!(a.batch_size)),
            ("epochs", serde_json::json!(a.epochs)),
            ("lr", serde_json::json!(a.lr)),
            ("lr_decay", serde_json::json!(a.lr_decay)),
            ("decay_every", serde_json::json!(a.decay_every)),
            ("clip_per_group", serde_json::json!(a.clip)),
            (
                "optimiser",
                serde_json::json!("two Adams (enc., dec.), torch semantics, no weight decay"),
            ),
            (
                "loss",
                serde_json::json!(match a.loss {
                    DarnnLoss::Mse => "MSE over (B, H, 2)",
                    DarnnLoss::Ade => "mean Euclidean distance over (B, H), eps 1e-6",
                }),
            ),
            (
                "init",
                serde_json::json!(
                    "TF defaults: Glorot-uniform kernels, zero biases, forget bias 1"
                ),
            ),
            (
                "split",
                serde_json::json!(
                    "chronological per cluster: first 80 % train, next 10 % val, last 10 % test"
                ),
            ),
            ("final_state", serde_json::json!(self.final_state())),
            ("targets", serde_json::to_value(a.targets)?),
            ("encoding", serde_json::to_value(self.cfg.encoding)?),
            ("val_history", serde_json::to_value(history)?),
        ] {
            recipe.insert(k.to_string(), v);
        }
        Ok(recipe)
    }
}

/// The manifest's metric summary of DA-RNN metrics (no spread measures).
pub(super) fn summary(m: &DarnnMetrics) -> MetricSummary {
    MetricSummary {
        ade: m.ade,
        fde: m.fde,
        de_std: 0.0,
        fde_std: 0.0,
        n_windows: m.n_windows,
        n_agents: m.n_windows,
    }
}
