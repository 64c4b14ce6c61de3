//! The SGAN family as a [`Predictor`]: SGAN, NeuroSyM-SGAN and its constant-alpha ablation, loaded
//! from a model file (or a released SGAN checkpoint) and run batched.
//!
//! One call packs every job's agents into one batch: the encoder and the pooling run once over all
//! scenes; the decoder runs once over all samples of all jobs (rows: job-major, then sample, then
//! agent). Each job's noise comes from `Rng::new(seed)`, one `noise_dim` vector per sample drawn in
//! sample order (global noise: shared by the scene's agents), so a forecast is reproducible and does
//! not depend on what it was batched with ([`packing`], shared with the fast path). The NeuroSyM
//! weights are made by [`PairWeighting`], the same code the trainer uses.

use std::collections::HashMap;

use candle_core::{DType, Device, Tensor};
use candle_nn::VarBuilder;

use crate::model_file::{Manifest, ModelFileError, QtcSettings};
use crate::predictor::{Architecture, ModelSpec, PredictJob, Prediction, Predictor, check_jobs};
use crate::sgan::{Generator, Pooling, SceneIndex, SganConfig, packing};
use crate::{Error, Result};

/// Where the trainer and older code import it from; it lives next to the pooling it feeds.
pub use crate::sgan::PairWeighting;

/// SGAN / NeuroSyM-SGAN generator ready to serve.
#[derive(Debug)]
pub struct SganPredictor {
    spec: ModelSpec,
    generator: Generator,
    weighting: Option<PairWeighting>,
    device: Device,
}

impl SganPredictor {
    /// Builds the predictor from a configuration and generator tensors (PyTorch names).
    pub fn from_tensors(
        spec: ModelSpec,
        cfg: &SganConfig,
        qtc: Option<&QtcSettings>,
        tensors: HashMap<String, Tensor>,
    ) -> std::result::Result<Self, ModelFileError> {
        let device = Device::Cpu;
        let incompatible = |e: Error| ModelFileError::Incompatible(e.to_string());
        let neurosym = cfg.pooling == Pooling::NeuroSym;
        let weighting = match (neurosym, qtc) {
            (true, Some(q)) => Some(PairWeighting::new(q).map_err(incompatible)?),
            (true, None) => {
                return Err(ModelFileError::Incompatible(
                    "NeuroSyM pooling without QTC settings".into(),
                ));
            }
            (false, _) => None,
        };
        let vb = VarBuilder::from_tensors(tensors, DType::F32, &device);
        let generator = Generator::new(cfg, vb).map_err(incompatible)?;
        Ok(Self {
            spec,
            generator,
            weighting,
            device,
        })
    }

    /// Builds the predictor from a parsed model file of the SGAN family.
    pub fn from_manifest(
        name: &str,
        manifest: &Manifest,
        tensors: HashMap<String, Tensor>,
    ) -> std::result::Result<Self, ModelFileError> {
        let cfg: SganConfig = manifest.config_checked(|c: &SganConfig| (c.obs_len, c.pred_len))?;
        let expected_pooling = match manifest.architecture {
            Architecture::Sgan => None,
            Architecture::NeurosymSgan | Architecture::NeurosymSganConst => Some(Pooling::NeuroSym),
            other => {
                return Err(ModelFileError::Incompatible(format!(
                    "{other} is not an SGAN-family model"
                )));
            }
        };
        if let Some(p) = expected_pooling {
            if cfg.pooling != p {
                return Err(ModelFileError::Incompatible(format!(
                    "architecture {} needs NeuroSyM pooling, config has {:?}",
                    manifest.architecture, cfg.pooling
                )));
            }
        } else if cfg.pooling == Pooling::NeuroSym {
            return Err(ModelFileError::Incompatible(
                "architecture sgan with NeuroSyM pooling".into(),
            ));
        }
        let spec = manifest.spec(name, manifest.qtc.map(|q| q.config), false);
        Self::from_tensors(spec, &cfg, manifest.qtc.as_ref(), tensors)
    }

    /// Builds the predictor from a released SGAN checkpoint converted to safetensors (metadata
    /// `args` holds the original training arguments).
    pub fn from_released(
        name: &str,
        metadata: &HashMap<String, String>,
        tensors: HashMap<String, Tensor>,
    ) -> std::result::Result<Self, ModelFileError> {
        let args: serde_json::Value = metadata
            .get("args")
            .ok_or(ModelFileError::MissingManifest)
            .and_then(|a| {
                serde_json::from_str(a)
                    .map_err(|e| ModelFileError::BadManifest(format!("args: {e}")))
            })?;
        let cfg = SganConfig::from_sgan_args(&args)
            .map_err(|e| ModelFileError::Incompatible(e.to_string()))?;
        let spec = ModelSpec {
            name: name.to_string(),
            version: metadata
                .get("variant")
                .cloned()
                .unwrap_or_else(|| "released".into()),
            architecture: Architecture::Sgan,
            obs_len: cfg.obs_len,
            pred_len: cfg.pred_len,
            max_horizon: cfg.pred_len,
            time_step: 0.4,
            qtc: None,
            uses_static_objects: false,
        };
        Self::from_tensors(spec, &cfg, None, tensors)
    }

    /// The generator.
    pub fn generator(&self) -> &Generator {
        &self.generator
    }

    /// The pair weighting of NeuroSyM models.
    pub fn weighting(&self) -> Option<&PairWeighting> {
        self.weighting.as_ref()
    }
}

impl Predictor for SganPredictor {
    fn spec(&self) -> &ModelSpec {
        &self.spec
    }

    fn predict_batch(&self, jobs: &[PredictJob<'_>]) -> Result<Vec<Prediction>> {
        check_jobs(&self.spec, jobs)?;
        let cfg = self.generator.config();
        let obs_len = cfg.obs_len;
        // Jobs with agents, in order; empty scenes get empty predictions.
        let live: Vec<usize> = (0..jobs.len())
            .filter(|&i| jobs[i].scene.num_agents > 0)
            .collect();
        let mut out = packing::empty_predictions(jobs);
        if live.is_empty() {
            return Ok(out);
        }
        let sizes: Vec<usize> = live.iter().map(|&i| jobs[i].scene.num_agents).collect();
        let n: usize = sizes.iter().sum();
        // Time-major (obs_len, n, 2) buffers over all live scenes.
        let (mut abs, mut rel, mut weights) = (Vec::new(), Vec::new(), Vec::new());
        let weighting = self.weighting.as_ref();
        packing::pack_observations(
            jobs,
            &live,
            obs_len,
            weighting,
            &mut abs,
            &mut rel,
            &mut weights,
        )?;
        let dev = &self.device;
        let obs_traj = Tensor::from_vec(abs, (obs_len, n, 2), dev)?;
        let obs_rel = Tensor::from_vec(rel, (obs_len, n, 2), dev)?;
        let scenes = SceneIndex::from_sizes(&sizes, dev)?;
        let weights = match weighting {
            Some(_) => {
                let rows = weights.len() / obs_len;
                Some(Tensor::from_vec(weights, (rows, obs_len), dev)?)
            }
            None => None,
        };
        // (obs_len, n, 2) -> (n, h_enc) -> (n, ctx)
        let final_h = self.generator.encode(&obs_rel)?;
        let ctx = self
            .generator
            .context(&final_h, &obs_traj, &scenes, weights.as_ref())?;
        // Decoder rows: job, sample, agent; each sample's noise vector repeated over its agents.
        let noise_dim = cfg.noise_dim;
        let last: Vec<f32> = obs_rel.get(obs_len - 1)?.flatten_all()?.to_vec1()?;
        let mut row_agent = Vec::new();
        let mut noise = Vec::new();
        let mut job_noise = Vec::new();
        let mut offset = 0u32;
        for (&i, &p) in live.iter().zip(&sizes) {
            job_noise.clear();
            packing::draw_noise(
                jobs[i].options,
                noise_dim,
                (cfg.noise_std, cfg.noise_draws),
                &mut job_noise,
            );
            for z in job_noise.chunks_exact(noise_dim) {
                for a in offset..offset + p as u32 {
                    row_agent.push(a);
                    let at = a as usize * 2;
                    let gate = cfg.noise_gate([last[at], last[at + 1]]);
                    noise.extend(z.iter().map(|&x| x * gate));
                }
            }
            offset += p as u32;
        }
        let m = row_agent.len();
        let idx = Tensor::from_vec(row_agent, m, dev)?;
        let z = Tensor::from_vec(noise, (m, noise_dim), dev)?;
        // (m, ctx) ++ (m, noise) -> (m, h_dec)
        let h0 = Tensor::cat(&[&ctx.index_select(&idx, 0)?, &z], 1)?;
        let last_rel = obs_rel.get(obs_len - 1)?.index_select(&idx, 0)?;
        // (m, h_dec), (m, 2) -> (pred_len, m, 2)
        let pred_rel = self.generator.decode_rows(&h0, &last_rel)?;
        let pred_rel: Vec<f32> = pred_rel.flatten_all()?.to_vec1()?;
        // Step-major output: row `row` at step t is at (t·m + row)·2.
        let rel_at = |row: usize, t: usize| {
            let at = (t * m + row) * 2;
            [pred_rel[at], pred_rel[at + 1]]
        };
        let mut row = 0;
        for &i in &live {
            let (prediction, next) =
                packing::accumulate(jobs[i].scene, jobs[i].options, cfg.pred_len, row, rel_at);
            out[i] = prediction;
            row = next;
        }
        Ok(out)
    }
}
