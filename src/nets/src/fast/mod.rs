//! A dedicated CPU inference path for the SGAN family (SGAN with and without pooling, NeuroSyM-SGAN,
//! NeuroSyM-SGAN-const): the served models are small (16–60 k parameters), and in the candle forward
//! the per-op overhead (dispatch, a fresh tensor per op, strided copies) costs more than the
//! arithmetic. This path computes the same function with plain f32 kernels on reused buffers.
//!
//! - module `weights`: the weights, taken from the same named tensors the candle generator loads,
//!   checked, transposed and with the chained linear layers folded.
//! - [`FastSgan`]: the forward on flat buffers ([`BatchInput`], [`FastScratch`]): encoder and pooling
//!   once per scene, the decoder for scenes × samples × agents in the batch dimension.
//! - [`FastSganPredictor`]: the [`Predictor`] around it, with the same noise draws as
//!   [`SganPredictor`] (per job `Rng::new(seed)`, one `noise_dim` vector per sample in sample order,
//!   shared by the scene's agents) and the same [`PairWeighting`], so both give the same forecast for
//!   the same job (to float rounding; tested to 1e-5 m).
//! - [`simd`]: run-time selection of an AVX-512F or AVX2 + FMA build of the kernels.
//! - [`flops_per_scene`]: the arithmetic this path performs per scene.
//!
//! [`crate::loader::predictor_from_bytes`] serves this path for the SGAN family unless
//! `NEUROSYM_INFERENCE=candle` ([`InferenceBackend`]).

mod flops;
mod forward;
mod kernels;
pub mod simd;
mod weights;

use std::collections::HashMap;
use std::sync::Mutex;

use candle_core::Tensor;
use neurosym_core::rng::Rng;

pub use flops::{FlopCount, flops_per_scene};
pub use forward::{BatchInput, FastScratch, FastSgan};

use crate::model_file::{Manifest, ModelFileError};
use crate::predictor::{ModelSpec, PredictJob, Prediction, Predictor, check_job};
use crate::sgan_predictor::{PairWeighting, SganPredictor};
use crate::{Error, Result};

/// Which implementation serves the SGAN family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InferenceBackend {
    /// [`FastSganPredictor`] (the default).
    #[default]
    Fast,
    /// [`SganPredictor`], the candle forward (the reference; also what training evaluates with).
    Candle,
}

impl InferenceBackend {
    /// The environment variable that selects the backend: `fast` (default) or `candle`.
    pub const ENV: &'static str = "NEUROSYM_INFERENCE";

    /// Reads [`InferenceBackend::ENV`]; unset or empty means [`InferenceBackend::Fast`], and any
    /// value other than `fast` / `candle` is an error (a typo should not silently pick one).
    pub fn from_env() -> Result<Self> {
        match std::env::var(Self::ENV) {
            Err(std::env::VarError::NotPresent) => Ok(Self::Fast),
            Ok(v) => v.parse(),
            Err(e) => Err(Error::Config(format!("{}: {e}", Self::ENV))),
        }
    }
}

impl std::str::FromStr for InferenceBackend {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim() {
            "" | "fast" => Ok(Self::Fast),
            "candle" => Ok(Self::Candle),
            other => Err(Error::Config(format!(
                "{}={other:?}: expected `fast` or `candle`",
                Self::ENV
            ))),
        }
    }
}

/// The predictor's flattened inputs, reused across calls.
#[derive(Debug, Default)]
struct InputBuffers {
    live: Vec<usize>,
    sizes: Vec<usize>,
    samples: Vec<usize>,
    obs_abs: Vec<f32>,
    obs_rel: Vec<f32>,
    pair_weights: Vec<f32>,
    noise: Vec<f32>,
}

/// One call's buffers: inputs and the forward's scratch.
#[derive(Debug, Default)]
struct Scratch {
    input: InputBuffers,
    work: FastScratch,
}

/// The SGAN family served by [`FastSgan`].
#[derive(Debug)]
pub struct FastSganPredictor {
    spec: ModelSpec,
    model: FastSgan,
    weighting: Option<PairWeighting>,
    /// Idle scratch sets; a call takes one (or makes the first) and puts it back, so concurrent
    /// callers (one worker per core) each reuse their own.
    scratch: Mutex<Vec<Scratch>>,
}

impl FastSganPredictor {
    /// Builds the fast predictor for the model that `reference` was built from, reading the weights
    /// from the same `tensors` (PyTorch names). The spec, configuration and pair weighting are
    /// `reference`'s, so both predict the same function.
    pub fn from_candle(
        reference: &SganPredictor,
        tensors: &HashMap<String, Tensor>,
    ) -> std::result::Result<Self, ModelFileError> {
        let cfg = reference.generator().config();
        let w = weights::FastWeights::from_tensors(cfg, tensors)?;
        Ok(Self {
            spec: reference.spec().clone(),
            model: FastSgan { w },
            weighting: reference.weighting().cloned(),
            scratch: Mutex::new(Vec::new()),
        })
    }

    /// Builds the predictor from a parsed model file (validated as [`SganPredictor::from_manifest`]).
    pub fn from_manifest(
        name: &str,
        manifest: &Manifest,
        tensors: HashMap<String, Tensor>,
    ) -> std::result::Result<Self, ModelFileError> {
        let reference = SganPredictor::from_manifest(name, manifest, tensors.clone())?;
        Self::from_candle(&reference, &tensors)
    }

    /// Builds the predictor from a released SGAN checkpoint (as [`SganPredictor::from_released`]).
    pub fn from_released(
        name: &str,
        metadata: &HashMap<String, String>,
        tensors: HashMap<String, Tensor>,
    ) -> std::result::Result<Self, ModelFileError> {
        let reference = SganPredictor::from_released(name, metadata, tensors.clone())?;
        Self::from_candle(&reference, &tensors)
    }

    /// The generator on flat buffers.
    pub fn model(&self) -> &FastSgan {
        &self.model
    }

    fn take_scratch(&self) -> Scratch {
        self.scratch
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .pop()
            .unwrap_or_default()
    }

    fn return_scratch(&self, s: Scratch) {
        self.scratch
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .push(s);
    }

    /// Flattens the live jobs (`b.live`) into `b`; returns the decoder steps to run.
    fn flatten(&self, jobs: &[PredictJob<'_>], b: &mut InputBuffers) -> Result<usize> {
        let t_len = self.model.obs_len();
        let nd = self.model.noise_dim();
        b.sizes.clear();
        b.samples.clear();
        b.noise.clear();
        b.pair_weights.clear();
        let mut steps = 0;
        for &i in &b.live {
            let j = &jobs[i];
            b.sizes.push(j.scene.num_agents);
            b.samples.push(j.options.samples);
            steps = steps.max(j.options.horizon.min(self.model.pred_len()));
        }
        let n: usize = b.sizes.iter().sum();
        b.obs_abs.resize(t_len * n * 2, 0.0);
        b.obs_rel.resize(t_len * n * 2, 0.0);
        let mut off = 0;
        for &i in &b.live {
            let sc = jobs[i].scene;
            let p = sc.num_agents;
            for t in 0..t_len {
                for a in 0..p {
                    let at = (t * n + off + a) * 2;
                    let q = sc.positions[t * p + a];
                    b.obs_abs[at] = q[0] as f32;
                    b.obs_abs[at + 1] = q[1] as f32;
                    // displacements in f64, as the candle path computes them
                    let d = if t == 0 {
                        [0.0, 0.0]
                    } else {
                        let prev = sc.positions[(t - 1) * p + a];
                        [q[0] - prev[0], q[1] - prev[1]]
                    };
                    b.obs_rel[at] = d[0] as f32;
                    b.obs_rel[at + 1] = d[1] as f32;
                }
            }
            if let Some(w) = &self.weighting {
                w.append(&sc.positions, p, t_len, &mut b.pair_weights)?;
            }
            // Noise as SganPredictor draws it: one vector per sample from the job's own generator.
            let mut rng = Rng::new(jobs[i].options.seed);
            for _ in 0..jobs[i].options.samples {
                let start = b.noise.len();
                b.noise.resize(start + nd, 0.0);
                rng.fill_normal_f32(&mut b.noise[start..]);
            }
            off += p;
        }
        Ok(steps)
    }

    /// Runs the live jobs of `s.input` and fills their predictions in `out`.
    fn run(&self, jobs: &[PredictJob<'_>], s: &mut Scratch, out: &mut [Prediction]) -> Result<()> {
        let steps = self.flatten(jobs, &mut s.input)?;
        let b = &s.input;
        let input = BatchInput {
            sizes: &b.sizes,
            samples: &b.samples,
            obs_abs: &b.obs_abs,
            obs_rel: &b.obs_rel,
            pair_weights: &b.pair_weights,
            noise: &b.noise,
            steps,
        };
        let rel = self.model.forward(&input, &mut s.work)?;
        let t_len = self.model.obs_len();
        // Accumulate displacements from the last observed position, in f64 (as SganPredictor).
        let mut row = 0;
        for &i in &b.live {
            let (sc, o) = (jobs[i].scene, jobs[i].options);
            let p = sc.num_agents;
            let h = o.horizon.min(steps);
            let mut positions = vec![[0.0; 2]; o.samples * o.horizon * p];
            for k in 0..o.samples {
                for a in 0..p {
                    let mut pos = sc.positions[(t_len - 1) * p + a];
                    let r = &rel[row * steps * 2..][..steps * 2];
                    for t in 0..h {
                        pos = [pos[0] + r[2 * t] as f64, pos[1] + r[2 * t + 1] as f64];
                        positions[(k * o.horizon + t) * p + a] = pos;
                    }
                    row += 1;
                }
            }
            out[i] = Prediction {
                samples: o.samples,
                horizon: o.horizon,
                num_agents: p,
                positions,
            };
        }
        Ok(())
    }
}

impl Predictor for FastSganPredictor {
    fn spec(&self) -> &ModelSpec {
        &self.spec
    }

    fn predict_batch(&self, jobs: &[PredictJob<'_>]) -> Result<Vec<Prediction>> {
        for job in jobs {
            check_job(&self.spec, job)?;
        }
        let mut out: Vec<Prediction> = jobs
            .iter()
            .map(|j| Prediction {
                samples: j.options.samples,
                horizon: j.options.horizon,
                ..Prediction::default()
            })
            .collect();
        if jobs.iter().all(|j| j.scene.num_agents == 0) {
            return Ok(out);
        }
        let mut s = self.take_scratch();
        s.input.live.clear();
        s.input
            .live
            .extend((0..jobs.len()).filter(|&i| jobs[i].scene.num_agents > 0));
        let result = self.run(jobs, &mut s, &mut out);
        self.return_scratch(s);
        result.map(|()| out)
    }
}
