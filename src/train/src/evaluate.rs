//! Best-of-K evaluation of any [`Predictor`] on scene windows: the code behind `neurosym-train eval`
//! and the final metrics the trainer writes into a model's manifest.

use anyhow::Result;
use neurosym_core::metrics::{
    COLLISION_DISTANCE, CollisionRate, CollisionSummary, Evaluation, MetricSummary, Protocol,
    collision_fractions, window_errors,
};
use neurosym_core::rng::Rng;
use neurosym_core::window::{SceneWindow, WindowConfig};
use neurosym_nets::predictor::{PredictJob, PredictOptions, Predictor, PreparedScene};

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
    let outcome = evaluate_windows_with(
        predictor,
        windows,
        wcfg,
        samples,
        &[protocol],
        false,
        seed,
        stream,
    )?;
    Ok(outcome.summaries[0])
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
}

/// As [`evaluate_windows`], scoring the same samples under each of `protocols` and, when
/// `collisions`, measuring the collision rate ([`COLLISION_DISTANCE`]) of the samples and of the
/// ground truth. Every summary equals what [`evaluate_windows`] gives for its protocol.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_windows_with(
    predictor: &dyn Predictor,
    windows: &[SceneWindow],
    wcfg: &WindowConfig,
    samples: usize,
    protocols: &[Protocol],
    collisions: bool,
    seed: u64,
    stream: u64,
) -> Result<WindowsOutcome> {
    let (obs_len, pred_len) = (wcfg.obs_len, wcfg.pred_len);
    anyhow::ensure!(
        predictor.spec().obs_len == obs_len && predictor.spec().max_horizon >= pred_len,
        "model {} reads {} frames and predicts up to {} steps; the evaluation needs {obs_len} and {pred_len}",
        predictor.spec().name,
        predictor.spec().obs_len,
        predictor.spec().max_horizon
    );
    let mut evs: Vec<Evaluation> = protocols
        .iter()
        .map(|p| Evaluation::new(*p, pred_len))
        .collect();
    let (mut cr, mut gt_cr) = (CollisionRate::new(), CollisionRate::new());
    for (c, chunk) in windows.chunks(EVAL_BATCH).enumerate() {
        let scenes: Vec<PreparedScene> = chunk
            .iter()
            .map(|w| PreparedScene {
                obs_len,
                num_agents: w.num_agents(),
                positions: w.head(obs_len).to_vec(),
                static_objects: Vec::new(),
            })
            .collect();
        let jobs: Vec<PredictJob<'_>> = scenes
            .iter()
            .enumerate()
            .map(|(i, scene)| PredictJob {
                scene,
                options: PredictOptions {
                    samples,
                    horizon: pred_len,
                    seed: window_seed(seed, stream, c * EVAL_BATCH + i),
                },
            })
            .collect();
        let predictions = predictor.predict_batch(&jobs)?;
        for (w, p) in chunk.iter().zip(&predictions) {
            let p_agents = w.num_agents();
            let errors = window_errors(&p.positions, w.tail(obs_len), samples, pred_len, p_agents);
            for ev in &mut evs {
                ev.add(&errors);
            }
            if collisions {
                let d = COLLISION_DISTANCE;
                cr.add(&collision_fractions(
                    &p.positions,
                    samples,
                    pred_len,
                    p_agents,
                    d,
                ));
                gt_cr.add(&collision_fractions(
                    w.tail(obs_len),
                    1,
                    pred_len,
                    p_agents,
                    d,
                ));
            }
        }
    }
    Ok(WindowsOutcome {
        summaries: evs.iter().map(Evaluation::summary).collect(),
        collisions: collisions.then(|| cr.summary()),
        gt_collisions: collisions.then(|| gt_cr.summary()),
    })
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
        let o = evaluate_windows_with(&cv, &set.windows, &cfg, 20, &both, true, 0, 0)?;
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
