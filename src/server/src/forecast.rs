//! From the model's output back to the wire: a [`Forecast`] with per-agent sample trajectories
//! for the agents the request selected, its warnings, interactions and timings.

use neurosym_nets::predictor::{ModelSpec, Prediction};
use neurosym_proto::{AgentForecast, Forecast, ModelRef, PROTOCOL_VERSION, Snapshot, Timings};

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
    let agents = prepared
        .outputs
        .iter()
        .map(|&a| AgentForecast {
            id: s.agents[a].id.clone(),
            samples: (0..k)
                .map(|sample| (0..h).map(|t| prediction.at(sample, t, a)).collect())
                .collect(),
        })
        .collect();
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
