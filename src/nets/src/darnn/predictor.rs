//! A DA-RNN model file as a [`Predictor`].
//!
//! For every agent of a [`PreparedScene`](crate::predictor::PreparedScene) (T = `obs_len` observed frames, every agent present) the
//! predictor builds that agent's cluster from the snapshot with the model's radius and n*
//! ([`neurosym_core::cluster`]): neighbours within the radius at some observed frame, the scene's
//! static objects (or, when the scene brings none, the objects the model was trained with), padding.
//! Overflow keeps the nearest members ([`Overflow::KeepNearest`]). All clusters of all jobs run in one
//! forward; the prediction of agent a is the centre prediction of its cluster.
//!
//! Differences from training windows, by construction of a snapshot: membership only sees the T
//! observed frames (training: the whole sequence), and alpha at the first observed frame is 0 for
//! neighbours (no step before it; training uses step r−1 → r when available).
//!
//! The model is deterministic: the K samples of a job are identical.

use std::collections::HashMap;

use candle_core::{DType, Device, Tensor};
use candle_nn::VarBuilder;
use neurosym_core::cluster::{
    ClusterBuilder, ClusterConfig, ClusterWindow, Overflow, Tracks, cluster_window,
};
use neurosym_core::qtc::QtcConfig;
use neurosym_core::track::Point;

use super::encoding::predict_windows;
use super::{Darnn, DarnnConfig};
use crate::model_file::{Manifest, ModelFileError};
use crate::predictor::{Architecture, ModelSpec, PredictJob, Prediction, Predictor, check_jobs};
use crate::{Error, Result};

/// A DA-RNN ready to serve.
#[derive(Debug)]
pub struct DarnnPredictor {
    spec: ModelSpec,
    net: Darnn,
    builder: ClusterBuilder,
    device: Device,
}

impl DarnnPredictor {
    /// Builds the predictor from a configuration, the QTC settings of its alpha and its tensors.
    pub fn from_tensors(
        spec: ModelSpec,
        cfg: &DarnnConfig,
        qtc: &QtcConfig,
        tensors: HashMap<String, Tensor>,
    ) -> std::result::Result<Self, ModelFileError> {
        let incompatible = |e: String| ModelFileError::Incompatible(e);
        let device = Device::Cpu;
        let vb = VarBuilder::from_tensors(tensors, DType::F32, &device);
        let net = Darnn::new(cfg, vb).map_err(|e| incompatible(e.to_string()))?;
        let builder = ClusterBuilder::new(
            ClusterConfig {
                radius: cfg.radius,
                n_star: cfg.n_star,
            },
            qtc,
        )
        .map_err(|e| incompatible(e.to_string()))?;
        Ok(Self {
            spec,
            net,
            builder,
            device,
        })
    }

    /// Builds the predictor from a parsed DA-RNN model file.
    pub fn from_manifest(
        name: &str,
        manifest: &Manifest,
        tensors: HashMap<String, Tensor>,
    ) -> std::result::Result<Self, ModelFileError> {
        let cfg: DarnnConfig =
            manifest.config_checked(|c: &DarnnConfig| (c.obs_len, c.pred_len))?;
        let wants_alpha = match manifest.architecture {
            Architecture::Darnn => false,
            Architecture::NeurosymDarnn => true,
            other => {
                return Err(ModelFileError::Incompatible(format!(
                    "{other} is not a DA-RNN model"
                )));
            }
        };
        if cfg.alpha_scaling != wants_alpha {
            return Err(ModelFileError::Incompatible(format!(
                "architecture {} with alpha_scaling {}",
                manifest.architecture, cfg.alpha_scaling
            )));
        }
        if wants_alpha && manifest.qtc.is_none() {
            return Err(ModelFileError::Incompatible(
                "neurosym-darnn without QTC settings".into(),
            ));
        }
        let qtc = manifest.qtc.map(|q| q.config);
        let spec = manifest.spec(name, if wants_alpha { qtc } else { None }, true);
        Self::from_tensors(spec, &cfg, &qtc.unwrap_or_default(), tensors)
    }

    /// The network.
    pub fn net(&self) -> &Darnn {
        &self.net
    }

    /// Predicts the centres of already cut windows in metres: `(windows.len(), horizon, 2)` values,
    /// row-major.
    pub fn predict_windows(&self, windows: &[&ClusterWindow], horizon: usize) -> Result<Vec<f32>> {
        predict_windows(&self.net, windows, horizon, &self.device)
    }
}

impl Predictor for DarnnPredictor {
    fn spec(&self) -> &ModelSpec {
        &self.spec
    }

    fn predict_batch(&self, jobs: &[PredictJob<'_>]) -> Result<Vec<Prediction>> {
        check_jobs(&self.spec, jobs)?;
        let cfg = self.net.config();
        let t = cfg.obs_len;
        let horizon = jobs.iter().map(|j| j.options.horizon).max().unwrap_or(1);
        let mut windows = Vec::new();
        for job in jobs {
            let s = job.scene;
            let tracks = Tracks::from_time_major(&s.positions, s.num_agents, t)
                .map_err(|e| Error::Input(e.to_string()))?;
            let objects: &[Point] = if s.static_objects.is_empty() {
                &cfg.static_objects
            } else {
                &s.static_objects
            };
            for a in 0..s.num_agents {
                let c = self
                    .builder
                    .build(&tracks, objects, a, Overflow::KeepNearest)
                    .map_err(|e| Error::Input(e.to_string()))?;
                let w = cluster_window(&c, 0, t, 0)
                    .ok_or_else(|| Error::Input("centre absent from its snapshot".into()))?;
                windows.push(w);
            }
        }
        let refs: Vec<&ClusterWindow> = windows.iter().collect();
        let pred = self.predict_windows(&refs, horizon)?;
        let mut out = Vec::with_capacity(jobs.len());
        let mut row = 0;
        for job in jobs {
            let (p, o) = (job.scene.num_agents, job.options);
            let mut positions = vec![[0.0; 2]; o.samples * o.horizon * p];
            for a in 0..p {
                for step in 0..o.horizon {
                    let at = ((row + a) * horizon + step) * 2;
                    let v = [pred[at] as f64, pred[at + 1] as f64];
                    for k in 0..o.samples {
                        positions[(k * o.horizon + step) * p + a] = v;
                    }
                }
            }
            row += p;
            out.push(Prediction {
                samples: o.samples,
                horizon: o.horizon,
                num_agents: p,
                positions,
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::darnn::DarnnBatch;
    use crate::darnn::init::tf_init;
    use crate::loader::predictor_from_bytes;
    use crate::model_file::{AlphaMode, FORMAT_VERSION, QtcSettings, write_model_file};
    use crate::predictor::{PredictOptions, PreparedScene};
    use candle_nn::VarMap;
    use neurosym_core::rng::Rng;
    use std::collections::BTreeMap;

    fn cfg() -> DarnnConfig {
        DarnnConfig {
            n_star: 5,
            obs_len: 3,
            pred_len: 4,
            enc_hidden: 8,
            dec_hidden: 6,
            input_attention: true,
            alpha_scaling: true,
            radius: 3.7,
            static_objects: vec![[1.0, 1.0], [40.0, 0.0]],
            encoding: crate::darnn::Encoding::Absolute,
        }
    }

    fn manifest(cfg: &DarnnConfig) -> Result<Manifest> {
        Ok(Manifest {
            format_version: FORMAT_VERSION,
            name: "d".into(),
            version: "v".into(),
            architecture: Architecture::NeurosymDarnn,
            config: serde_json::to_value(cfg).map_err(|e| Error::Config(e.to_string()))?,
            time_step: 0.4,
            obs_len: cfg.obs_len,
            pred_len: cfg.pred_len,
            qtc: Some(QtcSettings {
                config: QtcConfig {
                    threshold: 0.01,
                    ..QtcConfig::default()
                },
                alpha_mode: AlphaMode::Cnd,
                alpha_constant: None,
            }),
            training: None,
            metrics: BTreeMap::new(),
            created_at: 0.0,
            source_revision: "test".into(),
            purpose: None,
        })
    }

    /// The variables of `vm` as tensors under their names.
    fn varmap_tensors(vm: &VarMap) -> std::result::Result<HashMap<String, Tensor>, &'static str> {
        Ok(vm
            .data()
            .lock()
            .map_err(|_| "lock")?
            .iter()
            .map(|(k, v)| (k.clone(), v.as_tensor().clone()))
            .collect())
    }

    fn scene(objects: Vec<Point>) -> PreparedScene {
        let mut positions = Vec::new();
        for t in 0..3 {
            let t = t as f64;
            positions.extend([
                [0.3 * t, 0.0],
                [1.0, 2.0 - 0.2 * t],
                [9.0, 9.0],
                [0.5, 0.5 + 0.1 * t],
            ]);
        }
        PreparedScene {
            obs_len: 3,
            num_agents: 4,
            positions,
            static_objects: objects,
        }
    }

    #[test]
    fn save_load_gives_the_same_output() -> std::result::Result<(), Box<dyn std::error::Error>> {
        let cfg = cfg();
        let vm = VarMap::new();
        let net = Darnn::new(&cfg, VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu))?;
        tf_init(&vm, &mut Rng::new(11))?;
        let tensors = varmap_tensors(&vm)?;
        let m = manifest(&cfg)?;
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("d.safetensors");
        write_model_file(&path, &m, &tensors)?;
        let loaded = predictor_from_bytes("d", &std::fs::read(&path)?)?;
        let in_memory = DarnnPredictor::from_manifest("d", &m, tensors)?;
        let opts = PredictOptions {
            samples: 2,
            horizon: 4,
            seed: 0,
        };
        let s = scene(vec![]);
        let a = loaded.predict(&s, opts)?;
        let b = in_memory.predict(&s, opts)?;
        assert_eq!(a, b);
        assert_eq!(a.positions.len(), 2 * 4 * 4);
        // Samples are identical (deterministic model).
        for t in 0..4 {
            for ag in 0..4 {
                assert_eq!(a.at(0, t, ag), a.at(1, t, ag));
            }
        }
        // Agent a's prediction is the centre prediction of its own cluster, by the varmap-backed net.
        let tracks = Tracks::from_time_major(&s.positions, 4, 3)?;
        let c = in_memory
            .builder
            .build(&tracks, &cfg.static_objects, 1, Overflow::KeepNearest)?;
        let w = cluster_window(&c, 0, 3, 0).ok_or("window")?;
        let batch = DarnnBatch::from_windows(&[&w], &cfg, &Device::Cpu)?;
        let direct: Vec<f32> = net.forward(&batch, 4)?.pred.flatten_all()?.to_vec1()?;
        for t in 0..4 {
            let p = a.at(0, t, 1);
            // Batched with the other clusters vs alone: equal up to matmul rounding.
            assert!((p[0] as f32 - direct[2 * t]).abs() < 1e-5);
            assert!((p[1] as f32 - direct[2 * t + 1]).abs() < 1e-5);
        }
        // A scene's own objects replace the model's.
        let other = loaded.predict(&scene(vec![[0.0, 1.0]]), opts)?;
        assert_ne!(other, a);
        assert!(loaded.spec().uses_static_objects);
        Ok(())
    }

    #[test]
    fn inconsistent_manifests_are_refused() -> std::result::Result<(), Box<dyn std::error::Error>> {
        let cfg = cfg();
        let vm = VarMap::new();
        Darnn::new(&cfg, VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu))?;
        let tensors = varmap_tensors(&vm)?;
        let mut m = manifest(&cfg)?;
        m.architecture = Architecture::Darnn;
        assert!(DarnnPredictor::from_manifest("d", &m, tensors.clone()).is_err());
        let mut m = manifest(&cfg)?;
        m.qtc = None;
        assert!(DarnnPredictor::from_manifest("d", &m, tensors.clone()).is_err());
        let mut m = manifest(&cfg)?;
        m.pred_len = 9;
        assert!(DarnnPredictor::from_manifest("d", &m, tensors.clone()).is_err());
        let mut missing = tensors;
        missing.remove("enc.attn.w_e.weight");
        assert!(matches!(
            DarnnPredictor::from_manifest("d", &manifest(&cfg)?, missing),
            Err(ModelFileError::Incompatible(_))
        ));
        Ok(())
    }
}
