//! `neurosym/v1/qtc`: the QTC labeller as a service. The request is a [`Snapshot`] (same type,
//! same codecs as predict); the labelling options travel as selector parameters
//! ([`QtcParams`], e.g. `neurosym/v1/qtc?calculus=bc;threshold=0.05;ids=robot`), so that the
//! snapshot is byte for byte what a predict query would send. The reply is a [`QtcLabels`].
//!
//! [`Snapshot`]: crate::Snapshot

use std::fmt;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::forecast::{Interactions, Timings, Warning};
use crate::message::{default_version, impl_message};

/// The reply of `neurosym/v1/qtc`: the pairwise QTC states and alpha weights of a snapshot's
/// agents over a window resampled to a step. Travels in the request's codec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct QtcLabels {
    /// Protocol version; 1.
    #[serde(default = "default_version")]
    pub version: u32,
    /// The snapshot's `request_id`, echoed.
    pub request_id: String,
    /// The snapshot's `stamp`, echoed: the time of the last frame of the window.
    pub stamp: f64,
    /// The snapshot's `frame_id`, echoed.
    pub frame_id: String,
    /// Seconds between two frames of the window (the default model's step).
    pub time_step: f64,
    /// Frames in the window; frame f is at `stamp - (frames - 1 - f)·time_step`.
    pub frames: u32,
    /// The q1/q2 rule used: `projection` or `distance`.
    pub q12_rule: Q12,
    /// Calculus, threshold, agents and, per ordered pair, one state per step (frame f to
    /// f+1) and one alpha weight per frame (frame 0 is 0: it has no step before it).
    pub interactions: Interactions,
    /// Things the server changed or doubted about the input (short histories, unknown ids).
    #[serde(default)]
    pub warnings: Vec<Warning>,
    /// Where the time went on the server (`queue_us` and `total_us`; no forward pass).
    #[serde(default)]
    pub timings: Timings,
}

impl_message!(QtcLabels, "qtc_labels", bincode: true);

/// A QTC calculus, as a selector parameter (`calculus=c`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum QtcCalculus {
    /// QTC_B: distance only (2 symbols).
    B,
    /// QTC_C: distance and side (4 symbols).
    C,
    /// QTC_BC: QTC_B far apart, QTC_C close by.
    Bc,
    /// QTC_C2: QTC_C plus speed and angle (6 symbols).
    C2,
}

impl QtcCalculus {
    /// Every calculus, in order.
    pub const ALL: [QtcCalculus; 4] = [Self::B, Self::C, Self::Bc, Self::C2];

    /// The parameter value: `b`, `c`, `bc` or `c2`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::B => "b",
            Self::C => "c",
            Self::Bc => "bc",
            Self::C2 => "c2",
        }
    }
}

/// How q1 and q2 are computed, as a selector parameter (`q12=projection`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Q12 {
    /// The displacement projected on the line between the agents (the double cross).
    Projection,
    /// The change of distance to the other agent's previous position.
    Distance,
}

impl Q12 {
    /// The parameter value: `projection` or `distance`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Projection => "projection",
            Self::Distance => "distance",
        }
    }
}

/// The selector parameters of a `neurosym/v1/qtc` query; every one is optional and defaults
/// to the settings of the server's default model (its calculus, threshold, q1/q2 rule, step
/// and observed frames).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct QtcParams {
    /// `calculus=b|c|bc|c2`.
    pub calculus: Option<QtcCalculus>,
    /// `threshold=<metres per step>`, finite and `>= 0`.
    pub threshold: Option<f64>,
    /// `q12=projection|distance`.
    pub q12: Option<Q12>,
    /// `frames=<n>`: frames in the window, at least 2.
    pub frames: Option<u32>,
    /// `ids=a|b|c`: only the pairs that involve one of these agents.
    pub ids: Option<Vec<String>>,
}

/// A selector parameter of `neurosym/v1/qtc` that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("selector parameter `{param}`: {reason}")]
pub struct ParamError {
    /// The parameter as written.
    pub param: String,
    /// Why it is refused.
    pub reason: String,
}

fn refuse(param: &str, reason: impl Into<String>) -> ParamError {
    ParamError {
        param: param.to_string(),
        reason: reason.into(),
    }
}

impl QtcParams {
    /// Parses zenoh selector parameters (`key=value` separated by `;`, list values separated
    /// by `|`). Unknown or repeated parameters and bad values are refused.
    pub fn parse(parameters: &str) -> Result<Self, ParamError> {
        let mut params = QtcParams::default();
        for field in parameters.split(';').filter(|f| !f.is_empty()) {
            let (key, value) = field.split_once('=').unwrap_or((field, ""));
            let repeated = match key {
                "calculus" => params.calculus.replace(parse_calculus(value)?).is_some(),
                "threshold" => params.threshold.replace(parse_threshold(value)?).is_some(),
                "q12" => params.q12.replace(parse_q12(value)?).is_some(),
                "frames" => params.frames.replace(parse_frames(value)?).is_some(),
                "ids" => params.ids.replace(parse_ids(value)?).is_some(),
                other => {
                    return Err(refuse(
                        other,
                        "unknown; known: calculus, threshold, q12, frames, ids",
                    ));
                }
            };
            if repeated {
                return Err(refuse(key, "given more than once"));
            }
        }
        Ok(params)
    }

    /// The parameters as a selector's parameter string (empty when all are defaults).
    pub fn to_parameters(&self) -> String {
        let mut fields = Vec::new();
        if let Some(c) = self.calculus {
            fields.push(format!("calculus={}", c.as_str()));
        }
        if let Some(t) = self.threshold {
            fields.push(format!("threshold={t}"));
        }
        if let Some(q) = self.q12 {
            fields.push(format!("q12={}", q.as_str()));
        }
        if let Some(f) = self.frames {
            fields.push(format!("frames={f}"));
        }
        if let Some(ids) = &self.ids {
            fields.push(format!("ids={}", ids.join("|")));
        }
        fields.join(";")
    }
}

impl fmt::Display for QtcParams {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_parameters())
    }
}

fn parse_calculus(value: &str) -> Result<QtcCalculus, ParamError> {
    let lower = value.to_ascii_lowercase();
    let name = lower.strip_prefix("qtc_").unwrap_or(&lower);
    QtcCalculus::ALL
        .into_iter()
        .find(|c| c.as_str() == name)
        .ok_or_else(|| refuse("calculus", format!("`{value}` is not one of b, c, bc, c2")))
}

fn parse_threshold(value: &str) -> Result<f64, ParamError> {
    match value.parse::<f64>() {
        Ok(t) if t.is_finite() && t >= 0.0 => Ok(t),
        _ => Err(refuse(
            "threshold",
            format!("`{value}` is not a finite number >= 0 (metres per step)"),
        )),
    }
}

fn parse_q12(value: &str) -> Result<Q12, ParamError> {
    [Q12::Projection, Q12::Distance]
        .into_iter()
        .find(|q| q.as_str().eq_ignore_ascii_case(value))
        .ok_or_else(|| refuse("q12", format!("`{value}` is not projection or distance")))
}

fn parse_frames(value: &str) -> Result<u32, ParamError> {
    match value.parse::<u32>() {
        Ok(n) if n >= 2 => Ok(n),
        _ => Err(refuse(
            "frames",
            format!("`{value}` is not a whole number >= 2"),
        )),
    }
}

fn parse_ids(value: &str) -> Result<Vec<String>, ParamError> {
    let ids: Vec<String> = value.split('|').map(str::to_owned).collect();
    if ids.iter().any(String::is_empty) {
        return Err(refuse("ids", "an id is empty (separate ids with `|`)"));
    }
    Ok(ids)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_parse_and_print_back() {
        let p = QtcParams::parse("calculus=bc;threshold=0.05;q12=distance;frames=4;ids=robot|p1")
            .expect("valid");
        assert_eq!(p.calculus, Some(QtcCalculus::Bc));
        assert_eq!(p.threshold, Some(0.05));
        assert_eq!(p.q12, Some(Q12::Distance));
        assert_eq!(p.frames, Some(4));
        assert_eq!(p.ids, Some(vec!["robot".to_string(), "p1".to_string()]));
        assert_eq!(QtcParams::parse(&p.to_parameters()), Ok(p));
        assert_eq!(QtcParams::parse(""), Ok(QtcParams::default()));
        assert_eq!(
            QtcParams::parse("calculus=QTC_C2").map(|p| p.calculus),
            Ok(Some(QtcCalculus::C2))
        );
    }

    #[test]
    fn bad_parameters_are_named() {
        for (text, param) in [
            ("calculus=d", "calculus"),
            ("threshold=-1", "threshold"),
            ("threshold=nan", "threshold"),
            ("q12=x", "q12"),
            ("frames=1", "frames"),
            ("ids=a||b", "ids"),
            ("colour=red", "colour"),
            ("calculus=b;calculus=c", "calculus"),
        ] {
            let err = QtcParams::parse(text).expect_err(text);
            assert_eq!(err.param, param, "{text}: {err}");
        }
    }
}
