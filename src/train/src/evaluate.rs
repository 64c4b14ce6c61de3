//! Best-of-K evaluation of any [`Predictor`] on scene windows: the code behind `neurosym-train eval`
//! and the final metrics the trainer writes into a model's manifest.

use anyhow::Result;
use neurosym_core::metrics::{Evaluation, MetricSummary, Protocol, window_errors};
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
    let (obs_len, pred_len) = (wcfg.obs_len, wcfg.pred_len);
    anyhow::ensure!(
        predictor.spec().obs_len == obs_len && predictor.spec().max_horizon >= pred_len,
        "model {} reads {} frames and predicts up to {} steps; the evaluation needs {obs_len} and {pred_len}",
        predictor.spec().name,
        predictor.spec().obs_len,
        predictor.spec().max_horizon
    );
    let mut ev = Evaluation::new(protocol, pred_len);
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
            ev.add(&window_errors(
                &p.positions,
                w.tail(obs_len),
                samples,
                pred_len,
                w.num_agents(),
            ));
        }
    }
    Ok(ev.summary())
}
