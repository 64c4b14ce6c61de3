//! Scoring per-person modes in an evaluation: each window's M joint draws reduced to K modes per
//! person ([`neurosym_core::modes`]) for every K asked, scored against the recorded futures with
//! minADE_K, minFDE_K, MR_K and brier-minFDE_K ([`neurosym_core::mode_metrics`]).

use anyhow::Result;
use neurosym_core::mode_metrics::{ModeEvaluation, ModeSummary, mode_errors};
use neurosym_core::modes::{ModeConfig, scene_modes};
use neurosym_core::track::Point;

/// Which modes an evaluation scores.
#[derive(Debug, Clone, PartialEq)]
pub struct ModesPlan {
    /// Joint draws M per window (the forward's samples).
    pub draws: usize,
    /// The K values, each reduced from the same M draws.
    pub ks: Vec<usize>,
    /// The rule, space and representative of the reduction (its `k` is replaced by each K).
    pub reduction: ModeConfig,
}

/// The running sums of a [`ModesPlan`], one per K.
#[derive(Debug, Clone)]
pub struct ModeScorer {
    plan: ModesPlan,
    sums: Vec<ModeEvaluation>,
}

impl ModeScorer {
    /// Empty sums for `plan`.
    pub fn new(plan: ModesPlan) -> Self {
        let sums = vec![ModeEvaluation::default(); plan.ks.len()];
        Self { plan, sums }
    }

    /// Scores one window: `draws` as the model returned them (`(m * pred_len + t) * p + agent`,
    /// M = the plan's draws), `truth` its recorded future (`t * p + agent`).
    pub fn add(
        &mut self,
        draws: &[Point],
        truth: &[Point],
        pred_len: usize,
        p: usize,
    ) -> Result<()> {
        for (k, sum) in self.plan.ks.iter().zip(&mut self.sums) {
            let reduction = ModeConfig {
                k: *k,
                ..self.plan.reduction
            };
            let modes = scene_modes(draws, pred_len, p, &reduction)?;
            for (a, agent_modes) in modes.iter().enumerate() {
                let gt: Vec<Point> = (0..pred_len).map(|t| truth[t * p + a]).collect();
                if let Some(e) = mode_errors(agent_modes, &gt) {
                    sum.add(&e);
                }
            }
        }
        Ok(())
    }

    /// The summaries, in the plan's K order.
    pub fn summaries(&self) -> Vec<ModeSummary> {
        self.plan
            .ks
            .iter()
            .zip(&self.sums)
            .map(|(k, s)| s.summary(*k))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_people_one_right_and_one_missed() -> Result<()> {
        // 2 draws × 2 steps × 2 agents; agent 0's draws match the truth, agent 1's end 3 m off.
        let truth = [[1.0, 0.0], [0.0, 1.0], [2.0, 0.0], [0.0, 2.0]];
        let mut draws = Vec::new();
        for _ in 0..2 {
            draws.extend([[1.0, 0.0], [0.0, 1.0], [2.0, 0.0], [3.0, 2.0]]);
        }
        let mut scorer = ModeScorer::new(ModesPlan {
            draws: 2,
            ks: vec![1, 2],
            reduction: ModeConfig::default(),
        });
        scorer.add(&draws, &truth, 2, 2)?;
        for s in scorer.summaries() {
            assert_eq!(s.n_agents, 2);
            assert!((s.min_fde - 1.5).abs() < 1e-12, "{s:?}");
            assert!((s.miss_rate - 0.5).abs() < 1e-12);
            assert!(
                (s.brier_min_fde - 1.5).abs() < 1e-12,
                "one mode of confidence 1 each"
            );
        }
        Ok(())
    }
}
