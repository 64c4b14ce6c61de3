//! From a snapshot to the model's input.
//!
//! [`decode`] applies the payload limit and the protocol version; [`validate`] the rules that do
//! not depend on the model (finite numbers, ids, sorted histories, limits); [`prepare`] those that
//! do (horizon, resampling to the model's step and window, interactions), and collects the
//! warnings. The way back, prediction to forecast, is [`crate::forecast`].

use std::collections::HashSet;
use std::sync::atomic::{AtomicU64, Ordering};

use neurosym_core::modes::ModeConfig;
use neurosym_core::resample::{ShortHistory, resample, validate_history};
use neurosym_core::track::{Point, StampedPoint};
use neurosym_nets::predictor::{ModelSpec, PredictJob, PredictOptions, PreparedScene, check_job};
use neurosym_proto::{
    Codec, DecodeLimits, Horizon, Interactions, Snapshot, Warning, warning_codes,
};

use crate::config::{Limits, ServeConfig};
use crate::error::ServeError;
use crate::interaction::interactions;
use crate::registry::ServedModel;

/// Decodes a snapshot: payload limit first, then the body, then the version.
pub fn decode(codec: Codec, payload: &[u8], limits: &Limits) -> Result<Snapshot, ServeError> {
    Ok(codec.decode::<Snapshot>(payload, &DecodeLimits::new(limits.max_payload_bytes))?)
}

fn limit(what: String, limit: &'static str, max: impl TryInto<u64>) -> ServeError {
    ServeError::LimitExceeded {
        what,
        limit,
        max: max.try_into().unwrap_or(u64::MAX),
    }
}

fn finite(field: impl FnOnce() -> String, value: f64) -> Result<(), ServeError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ServeError::NonFinite {
            field: field(),
            value,
        })
    }
}

/// Checks the rules that hold for any model.
pub fn validate(s: &Snapshot, limits: &Limits) -> Result<(), ServeError> {
    finite(|| "stamp".into(), s.stamp)?;
    if s.agents.len() > limits.max_agents {
        return Err(limit(
            format!("scene has {} agents", s.agents.len()),
            "max_agents",
            limits.max_agents,
        ));
    }
    if s.static_objects.len() > limits.max_static_objects {
        return Err(limit(
            format!("scene has {} static objects", s.static_objects.len()),
            "max_static_objects",
            limits.max_static_objects,
        ));
    }
    let mut ids = HashSet::with_capacity(s.agents.len());
    for (index, agent) in s.agents.iter().enumerate() {
        new_id("agents", index, &agent.id, &mut ids)?;
        if agent.history.len() > limits.max_history_points {
            return Err(limit(
                format!(
                    "agent `{}` has {} history points",
                    agent.id,
                    agent.history.len()
                ),
                "max_history_points",
                limits.max_history_points,
            ));
        }
        validate_history(&core_history(&agent.history)).map_err(|source| ServeError::History {
            agent: agent.id.clone(),
            source,
        })?;
    }
    let mut object_ids = HashSet::with_capacity(s.static_objects.len());
    for (index, object) in s.static_objects.iter().enumerate() {
        new_id("static_objects", index, &object.id, &mut object_ids)?;
        finite(|| format!("static_objects[{index}].x"), object.x)?;
        finite(|| format!("static_objects[{index}].y"), object.y)?;
    }
    let o = &s.options;
    count_option(
        "options.samples",
        o.samples,
        "max_samples",
        limits.max_samples,
    )?;
    count_option("options.modes", o.modes, "max_modes", limits.max_modes)?;
    count_option("options.draws", o.draws, "max_samples", limits.max_samples)
}

/// The id of `what[index]`: not empty, and not one of `seen` (which it then joins).
fn new_id<'a>(
    what: &'static str,
    index: usize,
    id: &'a str,
    seen: &mut HashSet<&'a str>,
) -> Result<(), ServeError> {
    if id.is_empty() {
        return Err(ServeError::EmptyId { what, index });
    }
    if !seen.insert(id) {
        return Err(ServeError::DuplicateId {
            what,
            id: id.to_owned(),
        });
    }
    Ok(())
}

/// A count option (`option`, for example `options.samples`): absent, or in 1..=`max` (the
/// limit `limit_name`).
fn count_option(
    option: &'static str,
    value: Option<u32>,
    limit_name: &'static str,
    max: u32,
) -> Result<(), ServeError> {
    match value {
        Some(0) => Err(ServeError::BadOption {
            option,
            reason: "must be at least 1".into(),
        }),
        Some(k) if k > max => Err(limit(format!("{option} is {k}"), limit_name, max)),
        _ => Ok(()),
    }
}

/// The draws a request's forward makes (M when it asks for modes, else its K samples) and its
/// mode reduction; M below the modes asked is `bad_request`.
fn draws_and_modes(
    s: &Snapshot,
    cfg: &ServeConfig,
    samples: usize,
) -> Result<(usize, Option<ModeConfig>), ServeError> {
    let Some(k) = s.options.modes else {
        return Ok((samples, None));
    };
    let m = s
        .options
        .draws
        .unwrap_or(cfg.modes.draws.min(cfg.limits.max_samples));
    if m < k {
        return Err(ServeError::BadOption {
            option: "options.draws",
            reason: format!("{m} draws cannot make {k} modes (draws must be at least modes)"),
        });
    }
    Ok((
        samples.max(m as usize),
        Some(cfg.modes.reduction(k as usize)),
    ))
}

fn core_history(history: &[neurosym_proto::StampedPoint]) -> Vec<StampedPoint> {
    history
        .iter()
        .map(|p| StampedPoint::new(p.t, p.x, p.y))
        .collect()
}

/// A snapshot turned into the model's input, with what the forecast needs to map back.
#[derive(Debug, Clone)]
pub struct PreparedRequest {
    /// The resampled scene: every agent of the snapshot, in snapshot order.
    pub scene: PreparedScene,
    /// Draws, horizon and seed of the forward.
    pub options: PredictOptions,
    /// Joint samples returned per agent (the first of the draws).
    pub samples: usize,
    /// The reduction of each agent's draws to modes, when asked for.
    pub modes: Option<ModeConfig>,
    /// Indices (into the snapshot's agents) of the agents to return, ascending.
    pub outputs: Vec<usize>,
    /// Warnings for the forecast.
    pub warnings: Vec<Warning>,
    /// The interactions block, when asked for.
    pub interactions: Option<Interactions>,
}

impl PreparedRequest {
    /// The job for `predict_batch`.
    pub fn job(&self) -> PredictJob<'_> {
        PredictJob {
            scene: &self.scene,
            options: self.options,
        }
    }
}

/// Horizon in steps, and a warning when seconds had to be rounded.
fn horizon_steps(
    h: Option<Horizon>,
    spec: &ModelSpec,
    limits: &Limits,
) -> Result<(usize, Option<Warning>), ServeError> {
    let max_steps = u64::from(limits.max_horizon_steps);
    let (steps, warning) = match h {
        None => (spec.pred_len as u64, None),
        Some(Horizon::Steps(0)) => {
            return Err(ServeError::BadOption {
                option: "options.horizon",
                reason: "steps must be at least 1".into(),
            });
        }
        Some(Horizon::Steps(n)) => {
            if u64::from(n) > max_steps {
                return Err(limit(
                    format!("options.horizon is {n} steps"),
                    "max_horizon_steps",
                    max_steps,
                ));
            }
            (u64::from(n), None)
        }
        Some(Horizon::Seconds(s)) => {
            if !s.is_finite() || s <= 0.0 {
                return Err(ServeError::BadOption {
                    option: "options.horizon",
                    reason: format!("seconds must be a finite number > 0, got {s}"),
                });
            }
            let exact = s / spec.time_step;
            let rounded = exact.round().max(1.0);
            if rounded > max_steps as f64 {
                return Err(limit(
                    format!(
                        "options.horizon of {s} s is {rounded} steps of {} s",
                        spec.time_step
                    ),
                    "max_horizon_steps",
                    max_steps,
                ));
            }
            let steps = rounded as u64;
            let covered = rounded * spec.time_step;
            let warning = ((covered - s).abs() > 1e-9 * s.max(1.0)).then(|| Warning {
                code: warning_codes::HORIZON_ROUNDED.into(),
                agent: None,
                message: format!(
                    "horizon of {s} s rounded to {steps} steps of {} s ({covered:.3} s)",
                    spec.time_step
                ),
            });
            (steps, warning)
        }
    };
    let steps = usize::try_from(steps).unwrap_or(usize::MAX);
    if steps > spec.max_horizon {
        return Err(ServeError::HorizonTooLong {
            steps,
            model: spec.name.clone(),
            max: spec.max_horizon,
        });
    }
    Ok((steps, warning))
}

fn short_history_warning(
    id: &str,
    report: &neurosym_core::resample::ResampleReport,
    obs_len: usize,
    policy: ShortHistory,
) -> Warning {
    let message = if report.single_point {
        format!(
            "a single history point: held in place over the {obs_len} observed steps (no velocity)"
        )
    } else {
        let how = match policy {
            ShortHistory::ConstantVelocity => "extrapolated backwards at constant velocity",
            ShortHistory::Replicate => "filled with the oldest point",
        };
        format!(
            "history covers {} of {obs_len} observed steps; the {} earlier steps were {how}",
            obs_len - report.back_extrapolated,
            report.back_extrapolated
        )
    };
    Warning {
        code: warning_codes::SHORT_HISTORY.into(),
        agent: Some(id.to_string()),
        message,
    }
}

/// A seed for a request that did not give one: distinct per call, not reproducible.
pub fn draw_seed() -> u64 {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    // splitmix64 of time xor a Weyl sequence.
    let mut z = now ^ NEXT.fetch_add(0x9E37_79B9_7F4A_7C15, Ordering::Relaxed);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Every agent's history resampled to `frames` points `time_step` apart ending at the stamp,
/// time-major (`positions[t * agents + a]`); a `short_history` warning per agent extended.
pub fn resample_window(
    s: &Snapshot,
    time_step: f64,
    frames: usize,
    cfg: &ServeConfig,
    warnings: &mut Vec<Warning>,
) -> Result<Vec<Point>, ServeError> {
    let p = s.agents.len();
    let policy = cfg.resample.policy();
    let mut positions = vec![[0.0; 2]; frames * p];
    for (a, agent) in s.agents.iter().enumerate() {
        let (points, report) = resample(
            &core_history(&agent.history),
            s.stamp,
            time_step,
            frames,
            &policy,
        )
        .map_err(|source| ServeError::History {
            agent: agent.id.clone(),
            source,
        })?;
        for (t, point) in points.into_iter().enumerate() {
            positions[t * p + a] = point;
        }
        if report.is_short() {
            warnings.push(short_history_warning(
                &agent.id,
                &report,
                frames,
                policy.short_history,
            ));
        }
    }
    Ok(positions)
}

/// Prepares a validated snapshot for `model`.
pub fn prepare(
    s: &Snapshot,
    model: &ServedModel,
    cfg: &ServeConfig,
) -> Result<PreparedRequest, ServeError> {
    let spec = model.predictor.spec();
    let (obs_len, p) = (spec.obs_len, s.agents.len());
    let mut warnings = Vec::new();
    let (horizon, rounded) = horizon_steps(s.options.horizon, spec, &cfg.limits)?;
    warnings.extend(rounded);
    let samples = s.options.samples.unwrap_or(cfg.default_samples) as usize;
    let (draws, modes) = draws_and_modes(s, cfg, samples)?;

    let outputs = match &s.options.agents {
        None => (0..p).collect(),
        Some(wanted) => {
            let mut outputs = Vec::with_capacity(wanted.len());
            for id in wanted {
                match s.agents.iter().position(|a| &a.id == id) {
                    Some(i) => outputs.push(i),
                    None => warnings.push(Warning {
                        code: warning_codes::UNKNOWN_AGENT.into(),
                        agent: Some(id.clone()),
                        message: format!(
                            "options.agents names `{id}`, which is not in the snapshot; skipped"
                        ),
                    }),
                }
            }
            outputs.sort_unstable();
            outputs.dedup();
            outputs
        }
    };

    let positions = resample_window(s, spec.time_step, obs_len, cfg, &mut warnings)?;
    let static_objects = if spec.uses_static_objects {
        s.static_objects.iter().map(|o| [o.x, o.y]).collect()
    } else {
        Vec::new()
    };
    let scene = PreparedScene {
        obs_len,
        num_agents: p,
        positions,
        static_objects,
    };
    let options = PredictOptions {
        samples: draws,
        horizon,
        seed: s.options.seed.unwrap_or_else(draw_seed),
    };
    check_job(
        spec,
        &PredictJob {
            scene: &scene,
            options,
        },
    )
    .map_err(|e| ServeError::Scene {
        model: spec.name.clone(),
        reason: e.to_string(),
    })?;

    let interactions = if s.options.include_interactions {
        let ids: Vec<String> = s.agents.iter().map(|a| a.id.clone()).collect();
        let block = interactions(&model.labeller, &model.qtc, &scene.positions, obs_len, &ids)
            .map_err(|e| ServeError::Internal(format!("QTC labelling failed: {e}")))?;
        Some(block)
    } else {
        None
    };
    Ok(PreparedRequest {
        scene,
        options,
        samples,
        modes,
        outputs,
        warnings,
        interactions,
    })
}

#[cfg(test)]
mod tests {
    use neurosym_proto::{AgentTrack, StampedPoint as WirePoint};

    use super::*;

    fn cv() -> ServedModel {
        crate::registry::plain_cv_for_tests()
    }

    fn agent(id: &str, times: &[f64]) -> AgentTrack {
        let history = times
            .iter()
            .map(|&t| WirePoint { t, x: t, y: 0.0 })
            .collect();
        AgentTrack {
            id: id.into(),
            kind: Default::default(),
            history,
        }
    }

    #[test]
    fn seconds_round_to_the_nearest_step_with_a_warning() -> Result<(), ServeError> {
        let spec = cv().predictor.spec().clone();
        let limits = Limits::default();
        assert_eq!(
            horizon_steps(Some(Horizon::Seconds(4.8)), &spec, &limits)?,
            (12, None)
        );
        let (steps, warning) = horizon_steps(Some(Horizon::Seconds(1.0)), &spec, &limits)?;
        assert_eq!(steps, 3);
        assert_eq!(
            warning.map(|w| w.code),
            Some(warning_codes::HORIZON_ROUNDED.to_string())
        );
        assert_eq!(
            horizon_steps(Some(Horizon::Seconds(0.01)), &spec, &limits)?.0,
            1
        );
        assert_eq!(horizon_steps(None, &spec, &limits)?, (12, None));
        assert!(matches!(
            horizon_steps(Some(Horizon::Steps(13)), &spec, &limits),
            Err(ServeError::HorizonTooLong {
                steps: 13,
                max: 12,
                ..
            })
        ));
        assert!(matches!(
            horizon_steps(Some(Horizon::Seconds(f64::NAN)), &spec, &limits),
            Err(ServeError::BadOption { .. })
        ));
        Ok(())
    }

    #[test]
    fn validation_names_the_agent_and_the_limit() {
        let limits = Limits {
            max_agents: 2,
            ..Limits::default()
        };
        let s = Snapshot::new(
            "r",
            1.0,
            "m",
            vec![agent("a", &[0.6, 1.0]), agent("a", &[1.0])],
        );
        let err = validate(&s, &limits).expect_err("duplicate");
        assert!(matches!(err, ServeError::DuplicateId { .. }), "{err}");
        let s = Snapshot::new("r", 1.0, "m", vec![agent("a", &[1.0, 0.6])]);
        assert!(
            validate(&s, &limits)
                .expect_err("unsorted")
                .to_string()
                .starts_with("agent `a`: history is not sorted")
        );
        let s = Snapshot::new(
            "r",
            1.0,
            "m",
            (0..3).map(|i| agent(&format!("a{i}"), &[1.0])).collect(),
        );
        assert_eq!(
            validate(&s, &limits).expect_err("too many").to_string(),
            "scene has 3 agents; the limit max_agents is 2"
        );
    }

    #[test]
    fn prepare_resamples_selects_and_warns() -> Result<(), ServeError> {
        let cfg = ServeConfig::default();
        let mut s = Snapshot::new(
            "r",
            2.8,
            "m",
            vec![
                agent("a", &[0.0, 0.4, 0.8, 1.2, 1.6, 2.0, 2.4, 2.8]),
                agent("b", &[2.4, 2.8]),
            ],
        );
        s.options.agents = Some(vec!["b".into(), "zz".into()]);
        let p = prepare(&s, &cv(), &cfg)?;
        assert_eq!(
            (p.scene.obs_len, p.scene.num_agents, p.outputs.clone()),
            (8, 2, vec![1])
        );
        // Agent a is on the grid; b is extended backwards at 1 m/s (x = t).
        assert!(
            (p.scene.positions[0][0] - 0.0).abs() < 1e-9
                && (p.scene.positions[1][0] - 0.0).abs() < 1e-9
        );
        let codes: Vec<&str> = p.warnings.iter().map(|w| w.code.as_str()).collect();
        assert_eq!(
            codes,
            [warning_codes::UNKNOWN_AGENT, warning_codes::SHORT_HISTORY]
        );
        assert_eq!((p.options.samples, p.options.horizon), (20, 12));
        Ok(())
    }
}
