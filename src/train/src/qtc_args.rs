//! The QTC flags of a training run (`--qtc-calculus`, `--qtc-threshold`, `--cnd-rule`, `--q12`):
//! the core's option types as clap value enums (the client's `neurosym qtc` and `neurosym cnd` take
//! the same types), turned into a validated [`QtcConfig`].

use anyhow::Result;
use clap::{Args, ValueEnum};
use neurosym_core::qtc::{Calculus, CndRule, Q12Rule, QtcConfig};
use serde::{Serialize, Serializer};

/// QTC settings of the alpha weights, shared by both training subcommands.
#[derive(Debug, Clone, Copy, Args, Serialize)]
pub struct QtcArgs {
    /// QTC calculus of the alpha weights.
    #[arg(long, value_enum, ignore_case = true, default_value_t = Calculus::C)]
    #[serde(serialize_with = "value_name")]
    pub qtc_calculus: Calculus,
    /// QTC threshold q in metres per step.
    #[arg(long, default_value_t = neurosym_core::qtc::DEFAULT_THRESHOLD)]
    pub qtc_threshold: f64,
    /// CND rule behind alpha.
    #[arg(long, value_enum, default_value_t = CndRule::Dominance)]
    pub cnd_rule: CndRule,
    /// q1/q2 rule.
    #[arg(long, value_enum, default_value_t = Q12Rule::Projection)]
    pub q12: Q12Rule,
}

impl QtcArgs {
    /// The QTC configuration of these flags (other settings at their defaults), validated.
    pub fn config(&self) -> Result<QtcConfig> {
        let cfg = QtcConfig {
            calculus: self.qtc_calculus,
            threshold: self.qtc_threshold,
            q12_rule: self.q12,
            cnd_rule: self.cnd_rule,
            ..QtcConfig::default()
        };
        cfg.validate()
            .map_err(|e| anyhow::anyhow!("QTC settings: {e}"))?;
        Ok(cfg)
    }
}

/// Serialises a value enum as its flag spelling (`c`, not the serde name `qtc_c`), the string a
/// run's recorded arguments have always held.
fn value_name<T: ValueEnum, S: Serializer>(value: &T, s: S) -> Result<S::Ok, S::Error> {
    let name = value
        .to_possible_value()
        .map(|v| v.get_name().to_string())
        .unwrap_or_default();
    s.serialize_str(&name)
}
