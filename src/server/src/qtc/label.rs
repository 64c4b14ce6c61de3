//! From a snapshot and the selector parameters to [`QtcLabels`]: predict's validation, the QTC
//! settings (the default model's, overridden by the parameters), the histories resampled to the
//! model's step by predict's own resampler, then the pairwise labelling of the `interactions`
//! block, optionally kept to the pairs that involve given ids.

use std::collections::HashMap;

use neurosym_core::qtc::{Calculus, Q12Rule, QtcConfig, SceneLabeller};
use neurosym_proto::{
    PROTOCOL_VERSION, Q12, QtcCalculus, QtcLabels, QtcParams, Snapshot, Timings, Warning,
    warning_codes,
};

use crate::config::ServeConfig;
use crate::error::ServeError;
use crate::interaction::interactions;
use crate::prepare::{resample_window, validate};
use crate::registry::ServedModel;

/// Labellers built so far, by setting; building one generates a CND (up to a few ms for
/// QTC_C2), so each is built once. Bounded: past [`Labellers::MAX`] settings it starts over.
#[derive(Debug, Default)]
pub struct Labellers {
    built: HashMap<(Calculus, u64, Q12Rule), SceneLabeller>,
}

impl Labellers {
    /// Most settings kept.
    const MAX: usize = 32;

    /// The labeller of `qtc` (whose other settings are the model's, fixed for its key).
    fn get(&mut self, qtc: &QtcConfig) -> Result<&SceneLabeller, ServeError> {
        let key = (qtc.calculus, qtc.threshold.to_bits(), qtc.q12_rule);
        if !self.built.contains_key(&key) {
            let labeller = SceneLabeller::new(qtc).map_err(|e| ServeError::BadOption {
                option: "selector parameters",
                reason: e.to_string(),
            })?;
            if self.built.len() >= Self::MAX {
                self.built.clear();
            }
            self.built.insert(key, labeller);
        }
        Ok(&self.built[&key])
    }
}

fn calculus(c: QtcCalculus) -> Calculus {
    match c {
        QtcCalculus::B => Calculus::B,
        QtcCalculus::C => Calculus::C,
        QtcCalculus::Bc => Calculus::Bc,
        QtcCalculus::C2 => Calculus::C2,
    }
}

fn q12_rule(q: Q12) -> Q12Rule {
    match q {
        Q12::Projection => Q12Rule::Projection,
        Q12::Distance => Q12Rule::Distance,
    }
}

fn q12_name(q: Q12Rule) -> Q12 {
    match q {
        Q12Rule::Projection => Q12::Projection,
        Q12Rule::Distance => Q12::Distance,
    }
}

/// The QTC settings of a query: `model`'s, with the parameters' overrides.
fn settings(model: &ServedModel, params: &QtcParams) -> QtcConfig {
    let mut qtc = model.qtc;
    if let Some(c) = params.calculus {
        qtc.calculus = calculus(c);
    }
    if let Some(t) = params.threshold {
        qtc.threshold = t;
    }
    if let Some(q) = params.q12 {
        qtc.q12_rule = q12_rule(q);
    }
    qtc
}

/// Labels `s` with the settings of `model` and `params`; `timings` go into the reply.
pub fn label(
    s: &Snapshot,
    params: &QtcParams,
    model: &ServedModel,
    cfg: &ServeConfig,
    labellers: &mut Labellers,
    timings: Timings,
) -> Result<QtcLabels, ServeError> {
    validate(s, &cfg.limits)?;
    let spec = model.predictor.spec();
    let frames = params.frames.map_or(spec.obs_len, |f| f as usize);
    if frames > cfg.limits.max_history_points {
        return Err(ServeError::LimitExceeded {
            what: format!("selector parameter frames is {frames}"),
            limit: "max_history_points",
            max: cfg.limits.max_history_points as u64,
        });
    }
    let qtc = settings(model, params);
    let labeller = labellers.get(&qtc)?;
    let mut warnings = Vec::new();
    let positions = resample_window(s, spec.time_step, frames, cfg, &mut warnings)?;
    let ids: Vec<String> = s.agents.iter().map(|a| a.id.clone()).collect();
    let mut block = interactions(labeller, &qtc, &positions, frames, &ids)
        .map_err(|e| ServeError::Internal(format!("QTC labelling failed: {e}")))?;
    if let Some(wanted) = &params.ids {
        for id in wanted.iter().filter(|id| !ids.contains(id)) {
            warnings.push(Warning {
                code: warning_codes::UNKNOWN_AGENT.into(),
                agent: Some(id.clone()),
                message: format!("ids names `{id}`, which is not in the snapshot; skipped"),
            });
        }
        block
            .pairs
            .retain(|p| wanted.contains(&p.ego) || wanted.contains(&p.other));
    }
    Ok(QtcLabels {
        version: PROTOCOL_VERSION,
        request_id: s.request_id.clone(),
        stamp: s.stamp,
        frame_id: s.frame_id.clone(),
        time_step: spec.time_step,
        frames: u32::try_from(frames).unwrap_or(u32::MAX),
        q12_rule: q12_name(qtc.q12_rule),
        interactions: block,
        warnings,
        timings,
    })
}

#[cfg(test)]
mod tests {
    use neurosym_proto::{AgentTrack, StampedPoint};

    use super::*;

    fn cv() -> ServedModel {
        crate::registry::plain_cv_for_tests()
    }

    /// k walks +x towards l, which stands; 3 points on the 0.4 s grid ending at 0.8.
    fn head_on() -> Snapshot {
        let agent = |id: &str, xs: [f64; 3]| AgentTrack {
            id: id.into(),
            kind: Default::default(),
            history: xs
                .iter()
                .enumerate()
                .map(|(i, &x)| StampedPoint {
                    t: 0.8 - (2 - i) as f64 * 0.4,
                    x,
                    y: 0.0,
                })
                .collect(),
        };
        Snapshot::new(
            "h",
            0.8,
            "map",
            vec![
                agent("k", [0.0, 1.0, 2.0]),
                agent("l", [5.0, 5.0, 5.0]),
                agent("m", [9.0, 9.0, 9.0]),
            ],
        )
    }

    fn run(params: &str) -> Result<QtcLabels, ServeError> {
        let params = QtcParams::parse(params).expect("valid parameters");
        let cfg = ServeConfig::default();
        label(
            &head_on(),
            &params,
            &cv(),
            &cfg,
            &mut Labellers::default(),
            Timings::default(),
        )
    }

    #[test]
    fn parameters_pick_calculus_window_and_pairs() -> Result<(), ServeError> {
        let all = run("frames=3")?;
        assert_eq!(
            (all.interactions.calculus.as_str(), all.frames, all.q12_rule),
            ("QTC_C", 3, Q12::Projection)
        );
        assert_eq!(all.interactions.pairs.len(), 6, "every ordered pair");
        assert_eq!(all.interactions.pairs[0].states, ["-000", "-000"]);
        let b = run("frames=3;calculus=b;ids=l|nobody")?;
        let pairs: Vec<(&str, &str)> = b
            .interactions
            .pairs
            .iter()
            .map(|p| (p.ego.as_str(), p.other.as_str()))
            .collect();
        assert_eq!(pairs, [("k", "l"), ("l", "k"), ("l", "m"), ("m", "l")]);
        assert_eq!(b.interactions.pairs[0].states, ["-0", "-0"]);
        assert_eq!(b.warnings.len(), 1);
        assert_eq!(b.warnings[0].agent.as_deref(), Some("nobody"));
        // The default window is the model's 8 frames: the 3 points are extended, with warnings.
        let long = run("")?;
        assert_eq!(long.frames, 8);
        assert!(
            long.warnings
                .iter()
                .all(|w| w.code == warning_codes::SHORT_HISTORY)
        );
        // 1 m per step does not exceed a 1 m threshold: k's approach reads as 0.
        let coarse = run("frames=3;threshold=1")?;
        assert_eq!(coarse.interactions.threshold, 1.0);
        assert_eq!(coarse.interactions.pairs[0].states, ["0000", "0000"]);
        Ok(())
    }

    #[test]
    fn limits_and_validation_are_predicts() {
        let err = run("frames=5000").expect_err("over max_history_points");
        assert!(matches!(err, ServeError::LimitExceeded { .. }), "{err}");
        let params = QtcParams::default();
        let mut s = head_on();
        s.agents[1].id = "k".into();
        let err = label(
            &s,
            &params,
            &cv(),
            &ServeConfig::default(),
            &mut Labellers::default(),
            Timings::default(),
        )
        .expect_err("duplicate id");
        assert!(matches!(err, ServeError::DuplicateId { .. }), "{err}");
    }
}
