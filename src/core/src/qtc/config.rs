//! `QtcConfig`: every QTC setting of spec §11 except `alpha_mode`, with serde and defaults.
//!
//! The defaults are documented constants so that the project default threshold, picked later by
//! the measured sweep of spec §4, is changed in one place.

use serde::{Deserialize, Serialize};

use super::calculus::Calculus;
use super::error::{QtcError, Result};

/// Default threshold q in metres per step (`qtc_threshold`, spec §4). Provisional: the project
/// default is picked from the measured sweep and will replace this value.
pub const DEFAULT_THRESHOLD: f64 = 0.0;

/// Default QTC_BC switching distance in metres (`qtc_bc_distance`, spec §2.3).
pub const DEFAULT_BC_DISTANCE: f64 = 1.22;

/// Default angular threshold of q6 in radians (`qtc_angle_threshold`, spec §2.3).
pub const DEFAULT_ANGLE_THRESHOLD: f64 = 0.0;

/// How q1 and q2 are computed (spec §2.2). A `clap::ValueEnum` with the `clap` feature.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Q12Rule {
    /// The double cross: the displacement projected on the line k→l (QSRlib). Default.
    #[default]
    Projection,
    /// Change of Euclidean distance to the other agent's previous position (public code).
    Distance,
}

/// Which rules generate the conceptual neighbourhood (spec §3.2, §3.3). A `clap::ValueEnum` with
/// the `clap` feature.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum CndRule {
    /// R1 continuity and R2 dominance: N(s) = (2^n − 1) + (3^z − 1). Default.
    #[default]
    Dominance,
    /// R1 continuity only: N(s) = 2^n·3^z − 1.
    Continuity,
}

/// All QTC settings. Missing serde fields take their defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct QtcConfig {
    /// The variant; the alpha CND is generated for it.
    pub calculus: Calculus,
    /// Threshold q in metres per step; all of q1..q5 compare lengths against it (strictly).
    pub threshold: f64,
    /// Rule for q1, q2.
    pub q12_rule: Q12Rule,
    /// QTC_BC: the QTC_C state is used when the *now* distance is `≤` this (metres).
    pub bc_distance: f64,
    /// QTC_C2: angular threshold of q6 in radians.
    pub angle_threshold: f64,
    /// Rules of the conceptual neighbourhood behind alpha.
    pub cnd_rule: CndRule,
    /// Sequence output only: merge consecutive equal states (before `validate`).
    pub collapse: bool,
    /// Sequence output only: insert one state between consecutive non-neighbours (spec §2.5).
    pub validate: bool,
}

impl Default for QtcConfig {
    fn default() -> Self {
        QtcConfig {
            calculus: Calculus::default(),
            threshold: DEFAULT_THRESHOLD,
            q12_rule: Q12Rule::default(),
            bc_distance: DEFAULT_BC_DISTANCE,
            angle_threshold: DEFAULT_ANGLE_THRESHOLD,
            cnd_rule: CndRule::default(),
            collapse: false,
            validate: false,
        }
    }
}

impl QtcConfig {
    /// The default configuration for `calculus`.
    pub fn for_calculus(calculus: Calculus) -> Self {
        QtcConfig {
            calculus,
            ..QtcConfig::default()
        }
    }

    /// Checks that every numeric field is finite and `>= 0`.
    pub fn validate(&self) -> Result<()> {
        for (field, value) in [
            ("threshold", self.threshold),
            ("bc_distance", self.bc_distance),
            ("angle_threshold", self.angle_threshold),
        ] {
            if !value.is_finite() || value < 0.0 {
                return Err(QtcError::InvalidConfig { field, value });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_matches_spec() {
        let c = QtcConfig::default();
        assert_eq!(c.calculus, Calculus::C);
        assert_eq!(c.threshold, DEFAULT_THRESHOLD);
        assert_eq!(c.q12_rule, Q12Rule::Projection);
        assert_eq!(c.bc_distance, 1.22);
        assert_eq!(c.angle_threshold, 0.0);
        assert_eq!(c.cnd_rule, CndRule::Dominance);
        assert!(!c.collapse && !c.validate);
        assert!(c.validate().is_ok());
    }

    #[test]
    fn serde_round_trip_and_partial_input() -> std::result::Result<(), serde_json::Error> {
        let c = QtcConfig {
            calculus: Calculus::C2,
            threshold: 0.02,
            q12_rule: Q12Rule::Distance,
            cnd_rule: CndRule::Continuity,
            validate: true,
            ..QtcConfig::default()
        };
        let text = serde_json::to_string(&c)?;
        assert!(text.contains("\"calculus\":\"qtc_c2\""), "{text}");
        assert!(text.contains("\"q12_rule\":\"distance\""), "{text}");
        assert!(text.contains("\"cnd_rule\":\"continuity\""), "{text}");
        assert_eq!(serde_json::from_str::<QtcConfig>(&text)?, c);
        let partial: QtcConfig = serde_json::from_str(r#"{"calculus": "qtc_bc"}"#)?;
        assert_eq!(partial, QtcConfig::for_calculus(Calculus::Bc));
        Ok(())
    }

    #[test]
    fn validate_rejects_negative_and_non_finite() {
        for bad in [-0.1, f64::NAN, f64::INFINITY] {
            let c = QtcConfig {
                threshold: bad,
                ..QtcConfig::default()
            };
            assert!(matches!(
                c.validate(),
                Err(QtcError::InvalidConfig {
                    field: "threshold",
                    ..
                })
            ));
        }
        let c = QtcConfig {
            bc_distance: -1.0,
            ..QtcConfig::default()
        };
        assert!(c.validate().is_err());
        let c = QtcConfig {
            angle_threshold: f64::NAN,
            ..QtcConfig::default()
        };
        assert!(c.validate().is_err());
    }
}
