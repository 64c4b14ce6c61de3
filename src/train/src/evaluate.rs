//! Best-of-K evaluation of any [`Predictor`] on scene windows: the code behind `neurosym-train eval`
//! and the final metrics the trainer writes into a model's manifest.

use anyhow::Result;
use neurosym_core::metrics::{
    COLLISION_DISTANCE, CollisionRate, CollisionSummary, Evaluation, MetricSummary, Protocol,
    collision_fractions, window_errors,
};
use neurosym_core::mode_metrics::ModeSummary;
use neurosym_core::rng::Rng;
use neurosym_core::window::{SceneWindow, WindowConfig};
use neurosym_nets::predictor::{PredictJob, PredictOptions, Prediction, Predictor, PreparedScene};

use crate::mode_scoring::{ModeScorer, ModesPlan};

/// Windows per `predict_batch` call.
const EVAL_BATCH: usize = 64;

/// The job seed of window `index`: a function of the run seed, the stream (one per scene) and the
/// window only, so a window's samples do not depend on batching or on the other windows.
pub fn window_seed(seed: u64, stream: u64, index: usize) -> u64 {
    Rng::with_stream(
        seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15),
        index as u64,
    )
    .next_u64()
}

/// Evaluates `predictor` on `windows` (observed frames in, future frames scored).
pub fn evaluate_windows(
    predictor: &dyn Predictor,
    windows: &[SceneWindow],
    wcfg: &WindowConfig,
    samples: usize,
    protocol: Protocol,
    seed: u64,
    stream: u64,
) -> Result<MetricSummary> {
    let plan = EvalPlan {
        samples,
        protocols: vec![protocol],
        collisions: false,
        modes: None,
        seed,
        stream,
    };
    Ok(evaluate_windows_with(predictor, windows, wcfg, &plan)?.summaries[0])
}

/// What one pass of [`evaluate_windows_with`] measures.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalPlan {
    /// Joint samples K scored best-of-K (the first K of the draws).
    pub samples: usize,
    /// The best-of-K protocols, each scored on the same samples.
    pub protocols: Vec<Protocol>,
    /// Also measure the collision rate ([`COLLISION_DISTANCE`]) of the samples and of the truth.
    pub collisions: bool,
    /// Also reduce M draws to per-person modes and score them.
    pub modes: Option<ModesPlan>,
    /// The run seed.
    pub seed: u64,
    /// The seed stream (one per scene: a scene's numbers do not depend on the others).
    pub stream: u64,
}

impl EvalPlan {
    /// Draws per window: the samples, or the modes' M when more.
    fn draws(&self) -> usize {
        self.modes
            .as_ref()
            .map_or(self.samples, |m| m.draws.max(self.samples))
    }
}

/// What [`evaluate_windows_with`] measured in one pass over the windows.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowsOutcome {
    /// ADE/FDE per requested protocol, in the order asked for (the same samples for each).
    pub summaries: Vec<MetricSummary>,
    /// Collision rate of the predicted samples (when asked for).
    pub collisions: Option<CollisionSummary>,
    /// Collision rate of the ground-truth futures (when asked for).
    pub gt_collisions: Option<CollisionSummary>,
    /// The modes' metrics per K (when asked for).
    pub modes: Vec<ModeSummary>,
}

/// As [`evaluate_windows`], scoring the same samples under each of the plan's protocols and, as
/// it asks, the collision rate and the per-person modes. Every summary equals what
/// [`evaluate_windows`] gives for its protocol when the plan draws no more than its samples.
pub fn evaluate_windows_with(
    predictor: &dyn Predictor,
    windows: &[SceneWindow],
    wcfg: &WindowConfig,
    plan: &EvalPlan,
) -> Result<WindowsOutcome> {
    let (obs_len, pred_len) = (wcfg.obs_len, wcfg.pred_len);
    anyhow::ensure!(
        predictor.spec().obs_len == obs_len && predictor.spec().max_horizon >= pred_len,
        "model {} reads {} frames and predicts up to {} steps; the evaluation needs {obs_len} and {pred_len}",
        predictor.spec().name,
        predictor.spec().obs_len,
        predictor.spec().max_horizon
    );
    let mut evs: Vec<Evaluation> = plan
        .protocols
        .iter()
        .map(|p| Evaluation::new(*p, pred_len))
        .collect();
    let (mut cr, mut gt_cr) = (CollisionRate::new(), CollisionRate::new());
    let mut modes = plan.modes.clone().map(ModeScorer::new);
    for (c, chunk) in windows.chunks(EVAL_BATCH).enumerate() {
        let predictions = predict_chunk(predictor, chunk, wcfg, plan, c * EVAL_BATCH)?;
        for (w, p) in chunk.iter().zip(&predictions) {
            let (p_agents, truth) = (w.num_agents(), w.tail(obs_len));
            // Deterministic models return one sample whatever was asked.
            let k = p.samples.min(plan.samples);
            let joint = &p.positions[..k * pred_len * p_agents];
            let errors = window_errors(joint, truth, k, pred_len, p_agents);
            for ev in &mut evs {
                ev.add(&errors);
            }
            if plan.collisions {
                let d = COLLISION_DISTANCE;
                cr.add(&collision_fractions(joint, k, pred_len, p_agents, d));
                gt_cr.add(&collision_fractions(truth, 1, pred_len, p_agents, d));
            }
            if let Some(scorer) = &mut modes {
                scorer.add(&p.positions, truth, pred_len, p_agents)?;
            }
        }
    }
    Ok(WindowsOutcome {
        summaries: evs.iter().map(Evaluation::summary).collect(),
        collisions: plan.collisions.then(|| cr.summary()),
        gt_collisions: plan.collisions.then(|| gt_cr.summary()),
        modes: modes.map_or(Vec::new(), |m| m.summaries()),
    })
}

/// The predictions of one chunk of windows, the first at index `first` of the run.
fn predict_chunk(
    predictor: &dyn Predictor,
    chunk: &[SceneWindow],
    wcfg: &WindowConfig,
    plan: &EvalPlan,
    first: usize,
) -> Result<Vec<Prediction>> {
    let scenes: Vec<PreparedScene> = chunk
        .iter()
        .map(|w| PreparedScene {
            obs_len: wcfg.obs_len,
            num_agents: w.num_agents(),
            positions: w.head(wcfg.obs_len).to_vec(),
            static_objects: Vec::new(),
        })
        .collect();
    let jobs = PredictJob::for_scenes(&scenes, |i| PredictOptions {
        samples: plan.draws(),
        horizon: wcfg.pred_len,
        seed: window_seed(plan.seed, plan.stream, first + i),
    });
    Ok(predictor.predict_batch(&jobs)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use neurosym_core::cv::ConstantVelocity;
    use neurosym_core::dataset::{EthUcyScene, Split, data_root};
    use neurosym_core::window::WindowSet;
    use neurosym_nets::predictor::CvPredictor;

    #[test]
    fn one_pass_equals_one_evaluation_per_protocol() -> Result<()> {
        let cfg = WindowConfig::sgan(8);
        let set = WindowSet::eth_ucy(&data_root(None), EthUcyScene::Eth, Split::Test, cfg)?;
        let cv = CvPredictor::new(0.4, 8, 8).with_model(ConstantVelocity::SCHOLLER);
        let both = [Protocol::Scene, Protocol::Agent];
        let plan = EvalPlan {
            samples: 20,
            protocols: both.to_vec(),
            collisions: true,
            modes: None,
            seed: 0,
            stream: 0,
        };
        let o = evaluate_windows_with(&cv, &set.windows, &cfg, &plan)?;
        for (i, p) in both.into_iter().enumerate() {
            let one = evaluate_windows(&cv, &set.windows, &cfg, 20, p, 0, 0)?;
            assert_eq!(o.summaries[i], one);
        }
        let (c, g) = (
            o.collisions.expect("asked"),
            o.gt_collisions.expect("asked"),
        );
        assert_eq!(c.n_windows, g.n_windows);
        assert!(c.n_windows > 0 && (0.0..=1.0).contains(&c.rate) && (0.0..=1.0).contains(&g.rate));
        Ok(())
    }
}
