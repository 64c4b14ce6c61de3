//! The `interactions` block of a forecast: pairwise QTC states and alpha weights of the
//! observed window, for `options.include_interactions`.
//!
//! Computed with the model's own QTC settings (`ModelSpec::qtc`), or `QtcConfig::default()` for
//! models that do not use QTC, by the same `SceneLabeller` the NeuroSyM models use, over the
//! resampled window the model sees. Every ordered pair of distinct agents is listed.

use neurosym_core::qtc::{QtcConfig, QtcError, SceneLabeller, StepFlag};
use neurosym_core::track::Point;
use neurosym_proto::{Interactions, PairInteraction};

/// The interactions of a time-major window (`positions[t * p + agent]`, `t` frames) whose agents
/// are `ids` (in the window's agent order).
pub fn interactions(
    labeller: &SceneLabeller,
    qtc: &QtcConfig,
    positions: &[Point],
    t: usize,
    ids: &[String],
) -> Result<Interactions, QtcError> {
    let p = ids.len();
    let steps = t.saturating_sub(1);
    let mut pairs = Vec::with_capacity(p * p.saturating_sub(1));
    if p >= 2 && t >= 1 {
        let labels = labeller.label(positions, None, p, t)?;
        let calculus = labels.calculus();
        for i in 0..p {
            for j in (0..p).filter(|&j| j != i) {
                // Every agent is present at every frame after resampling, so no state is missing;
                // an empty string would mark one.
                let states = (0..steps)
                    .map(|s| match labels.state(i, j, s) {
                        Some((code, flag)) if flag != StepFlag::Missing => calculus
                            .state(code)
                            .map(|st| st.to_string())
                            .unwrap_or_default(),
                        _ => String::new(),
                    })
                    .collect();
                let alpha = (0..t)
                    .map(|f| labels.weight(i, j, f).unwrap_or(0.0))
                    .collect();
                pairs.push(PairInteraction {
                    ego: ids[i].clone(),
                    other: ids[j].clone(),
                    states,
                    alpha,
                });
            }
        }
    }
    Ok(Interactions {
        calculus: qtc.calculus.name().to_uppercase(),
        threshold: qtc.threshold,
        agent_ids: ids.to_vec(),
        steps: u32::try_from(steps).unwrap_or(u32::MAX),
        pairs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_pair_reads_as_approaching() -> Result<(), QtcError> {
        // k walks +x, l walks -x towards it (the qtc module's doc example).
        let positions = [
            [0.0, 0.0],
            [5.0, 0.0],
            [1.0, 0.0],
            [4.0, 0.0],
            [2.0, 0.0],
            [3.0, 0.0],
        ];
        let qtc = QtcConfig::default();
        let labeller = SceneLabeller::new(&qtc)?;
        let ids = ["k".to_string(), "l".to_string()];
        let got = interactions(&labeller, &qtc, &positions, 3, &ids)?;
        assert_eq!(
            (got.calculus.as_str(), got.steps, got.pairs.len()),
            ("QTC_C", 2, 2)
        );
        assert_eq!(got.pairs[0].states, ["--00", "--00"]);
        assert_eq!(
            (got.pairs[0].ego.as_str(), got.pairs[0].other.as_str()),
            ("k", "l")
        );
        assert_eq!(got.pairs[0].alpha.len(), 3);
        assert_eq!(got.pairs[0].alpha[0], 0.0);
        let single = interactions(&labeller, &qtc, &positions[..3], 3, &ids[..1])?;
        assert!(single.pairs.is_empty());
        Ok(())
    }
}
