//! From the model's output back to the wire: a [`Forecast`] with per-agent sample trajectories
//! (the first of the draws) and, when asked for, per-agent modes reduced from all the draws, for
//! the agents the request selected, with its warnings, interactions and timings.

use neurosym_core::modes::{self, ModeConfig};
use neurosym_nets::predictor::{ModelSpec, Prediction};
use neurosym_proto::{
    AgentForecast, Forecast, ModelRef, PROTOCOL_VERSION, PathMode, Snapshot, Timings,
};

use crate::error::ServeError;
use crate::prepare::PreparedRequest;

/// The forecast of `prepared` from `prediction`; `timings.total_us` is filled in when sent.
pub fn forecast(
    s: &Snapshot,
    prepared: PreparedRequest,
    prediction: &Prediction,
    model: &ModelSpec,
    timings: Timings,
) -> Result<Forecast, ServeError> {
    let (k, h, p) = (
        prediction.samples,
        prediction.horizon,
        prediction.num_agents,
    );
    if p != prepared.scene.num_agents || prediction.positions.len() != k * h * p {
        return Err(ServeError::Internal(format!(
            "model `{}` returned {} points for {k} samples x {h} steps x {p} agents (scene has {} agents)",
            model.name,
            prediction.positions.len(),
            prepared.scene.num_agents
        )));
    }
    let returned = k.min(prepared.samples);
    let agents = prepared
        .outputs
        .iter()
        .map(|&a| {
            Ok(AgentForecast {
                id: s.agents[a].id.clone(),
                samples: (0..returned)
                    .map(|sample| (0..h).map(|t| prediction.at(sample, t, a)).collect())
                    .collect(),
                modes: match &prepared.modes {
                    Some(reduction) => agent_modes(prediction, a, reduction)?,
                    None => Vec::new(),
                },
            })
        })
        .collect::<Result<_, ServeError>>()?;
    Ok(Forecast {
        version: PROTOCOL_VERSION,
        request_id: s.request_id.clone(),
        stamp: s.stamp,
        frame_id: s.frame_id.clone(),
        model: ModelRef {
            name: model.name.clone(),
            version: model.version.clone(),
        },
        time_step: model.time_step,
        horizon: u32::try_from(h).unwrap_or(u32::MAX),
        agents,
        interactions: prepared.interactions,
        warnings: prepared.warnings,
        timings,
    })
}

/// Agent `a`'s modes from all the draws of `prediction`.
fn agent_modes(
    prediction: &Prediction,
    a: usize,
    reduction: &ModeConfig,
) -> Result<Vec<PathMode>, ServeError> {
    let (k, h) = (prediction.samples, prediction.horizon);
    let draws: Vec<[f64; 2]> = (0..k)
        .flat_map(|sample| (0..h).map(move |t| (sample, t)))
        .map(|(sample, t)| prediction.at(sample, t, a))
        .collect();
    let modes = modes::agent_modes(&draws, h, reduction)
        .map_err(|e| ServeError::Internal(format!("cannot reduce the draws to modes: {e}")))?;
    Ok(modes
        .into_iter()
        .map(|m| PathMode {
            confidence: m.confidence,
            path: m.path,
        })
        .collect())
}
