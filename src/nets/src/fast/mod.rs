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
//!   the same job (to float rounding; tested to 1e-5 m). Packing, noise draw and displacement
//!   accumulation are [`crate::sgan::packing`]'s, shared with [`SganPredictor`].
//! - [`simd`]: run-time selection of an AVX-512F or AVX2 + FMA build of the kernels.
//! - [`flops_per_scene`]: the arithmetic this path performs per scene.
//!
//! [`crate::loader::predictor_from_bytes`] serves this path for the SGAN family;
//! [`crate::loader::predictor_from_bytes_with`] takes the [`InferenceBackend`] (the server's
//! `inference` setting).

mod flops;
mod forward;
mod kernels;
mod madd;
mod neurosym_pool;
mod rational;
pub mod simd;
mod train;
mod weights;

use std::collections::HashMap;
use std::sync::Mutex;

use candle_core::Tensor;

pub use flops::{FlopCount, flops_per_scene, train_step_flops};
pub use forward::{BatchInput, FastScratch, FastSgan, WIDE_ROWS};
pub use train::{FastGeneratorStep, LossWeights, StepOutput, TrainBatch, TrainBuffers};

use crate::model_file::ModelFileError;
use crate::predictor::{ModelSpec, PredictJob, Prediction, Predictor, check_job};
use crate::sgan::{PairWeighting, packing};
use crate::sgan_predictor::SganPredictor;
use crate::{Error, Result};

/// Which implementation serves the SGAN family (`fast` or `candle` in configuration files and on
/// the command line, with the `clap` feature).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum InferenceBackend {
    /// [`FastSganPredictor`] (the default).
    #[default]
    Fast,
    /// [`SganPredictor`], the candle forward (the reference; also what training evaluates with).
    Candle,
}

impl std::str::FromStr for InferenceBackend {
    type Err = Error;
    /// `fast` (or empty) or `candle`; anything else is an error (a typo must not pick one).
    fn from_str(s: &str) -> Result<Self> {
        match s.trim() {
            "" | "fast" => Ok(Self::Fast),
            "candle" => Ok(Self::Candle),
            other => Err(Error::Config(format!(
                "inference backend {other:?}: expected `fast` or `candle`"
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
    /// callers (one worker per core) each reuse their own. They are the model's, freed with it:
    /// with one process-wide pool instead, the soak's replicas grew by 11 MiB in 24 minutes
    /// (1.9 MiB with these; docs/operations.md, "Soak"), the sets a swapped-out model grew
    /// (SGAN-20VP-20's larger pooling) staying behind.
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

    /// Flattens the live jobs (`b.live`) into `b` (the layout of [`packing`]); returns the
    /// decoder steps to run.
    fn flatten(&self, jobs: &[PredictJob<'_>], b: &mut InputBuffers) -> Result<usize> {
        let t_len = self.model.obs_len();
        let nd = self.model.noise_dim();
        b.sizes.clear();
        b.samples.clear();
        b.noise.clear();
        let mut steps = 0;
        for &i in &b.live {
            let j = &jobs[i];
            b.sizes.push(j.scene.num_agents);
            b.samples.push(j.options.samples);
            steps = steps.max(j.options.horizon.min(self.model.pred_len()));
            // One vector per sample, not repeated per agent: the forward broadcasts it.
            let sampling = (self.model.noise_std(), self.model.noise_draws());
            packing::draw_noise(j.options, nd, sampling, &mut b.noise);
        }
        packing::pack_observations(
            jobs,
            &b.live,
            t_len,
            self.weighting.as_ref(),
            &mut b.obs_abs,
            &mut b.obs_rel,
            &mut b.pair_weights,
        )?;
        Ok(steps)
    }

    /// Runs the live jobs of `s.input` and fills their predictions in `out`; with a `helper`
    /// scratch set, a large batch's decoder runs on two threads ([`FastSgan::forward_wide`]).
    fn run(
        &self,
        jobs: &[PredictJob<'_>],
        s: &mut Scratch,
        helper: Option<&mut Scratch>,
        out: &mut [Prediction],
    ) -> Result<()> {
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
        let rel = match helper {
            Some(helper) => self
                .model
                .forward_wide(&input, &mut s.work, &mut helper.work)?,
            None => self.model.forward(&input, &mut s.work)?,
        };
        // Row-major output: row `row` at step t is at (row·steps + t)·2.
        let rel_at = |row: usize, t: usize| {
            let at = (row * steps + t) * 2;
            [rel[at], rel[at + 1]]
        };
        let mut row = 0;
        for &i in &b.live {
            let (prediction, next) = packing::accumulate(
                jobs[i].scene,
                jobs[i].options,
                self.model.pred_len(),
                row,
                rel_at,
            );
            out[i] = prediction;
            row = next;
        }
        Ok(())
    }
}

impl Predictor for FastSganPredictor {
    fn spec(&self) -> &ModelSpec {
        &self.spec
    }

    fn predict_batch(&self, jobs: &[PredictJob<'_>]) -> Result<Vec<Prediction>> {
        self.predict_batch_wide(jobs, 1)
    }

    fn predict_batch_wide(
        &self,
        jobs: &[PredictJob<'_>],
        threads: usize,
    ) -> Result<Vec<Prediction>> {
        for job in jobs {
            check_job(&self.spec, job)?;
        }
        let mut out = packing::empty_predictions(jobs);
        if jobs.iter().all(|j| j.scene.num_agents == 0) {
            return Ok(out);
        }
        let mut s = self.take_scratch();
        s.input.live.clear();
        s.input
            .live
            .extend((0..jobs.len()).filter(|&i| jobs[i].scene.num_agents > 0));
        // a second scratch set only for a batch `forward_wide` splits
        let rows: usize = jobs
            .iter()
            .map(|j| j.scene.num_agents * j.options.samples)
            .sum();
        let mut helper = (threads > 1 && rows >= WIDE_ROWS).then(|| self.take_scratch());
        let result = self.run(jobs, &mut s, helper.as_mut(), &mut out);
        self.return_scratch(s);
        if let Some(h) = helper {
            self.return_scratch(h);
        }
        result.map(|()| out)
    }
}
