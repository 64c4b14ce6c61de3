//! The metrics of per-person modes (K paths with confidences; [`crate::modes`]), as planners
//! read them (docs/metrics.md):
//!
//! - **minADE_K / minFDE_K**: per person, the least mean / final displacement over its modes
//!   (the `agent` protocol over the modes);
//! - **MR_K** (miss rate): the share of persons whose best mode by final displacement ends more
//!   than [`MISS_DISTANCE`] from the truth;
//! - **brier-minFDE_K**: per person, minFDE_K + (1 − p)², p the confidence of the mode with the
//!   least final displacement (Argoverse 2's brier-minFDE): a model that puts little weight on
//!   its best mode pays for it.
//!
//! Each is a mean over the persons (agent-windows) of a split.

use serde::Serialize;

use crate::modes::Mode;
use crate::track::{Point, distance};

/// A mode whose end is farther than this from the truth misses (metres).
pub const MISS_DISTANCE: f64 = 2.0;

/// The errors of one person's modes against its true future.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeErrors {
    /// Least mean displacement over the modes (m).
    pub min_ade: f64,
    /// Least final displacement over the modes (m).
    pub min_fde: f64,
    /// The confidence of the mode with the least final displacement.
    pub best_confidence: f64,
}

impl ModeErrors {
    /// minFDE + (1 − p)².
    pub fn brier_min_fde(&self) -> f64 {
        self.min_fde + (1.0 - self.best_confidence).powi(2)
    }

    /// The best mode ends more than [`MISS_DISTANCE`] off.
    pub fn missed(&self) -> bool {
        self.min_fde > MISS_DISTANCE
    }
}

/// The errors of `modes` (each path as long as `truth`) against `truth`; `None` without modes.
pub fn mode_errors(modes: &[Mode], truth: &[Point]) -> Option<ModeErrors> {
    let t = truth.len().max(1) as f64;
    let mut out: Option<ModeErrors> = None;
    for mode in modes {
        let ade = mode
            .path
            .iter()
            .zip(truth)
            .map(|(p, q)| distance(*p, *q))
            .sum::<f64>()
            / t;
        let fde = match (mode.path.last(), truth.last()) {
            (Some(p), Some(q)) => distance(*p, *q),
            _ => 0.0,
        };
        let e = out.get_or_insert(ModeErrors {
            min_ade: ade,
            min_fde: fde,
            best_confidence: mode.confidence,
        });
        e.min_ade = e.min_ade.min(ade);
        if fde < e.min_fde {
            e.min_fde = fde;
            e.best_confidence = mode.confidence;
        }
    }
    out
}

/// Sums of mode errors over persons.
#[derive(Debug, Clone, Copy, Default)]
pub struct ModeEvaluation {
    n: usize,
    ade: f64,
    fde: f64,
    misses: usize,
    brier: f64,
}

/// The mode metrics of a split at one K (metres; `miss_rate` a share).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct ModeSummary {
    /// Modes asked per person.
    pub k: usize,
    /// Persons (agent-windows) scored.
    pub n_agents: usize,
    /// minADE_K.
    pub min_ade: f64,
    /// minFDE_K.
    pub min_fde: f64,
    /// MR_K.
    pub miss_rate: f64,
    /// brier-minFDE_K.
    pub brier_min_fde: f64,
}

impl ModeSummary {
    /// The Markdown table header of [`ModeSummary::markdown_row`], its first column `first`.
    pub fn markdown_header(first: &str) -> String {
        format!(
            "| {first} | K | minADE | minFDE | MR % | brier-minFDE | agents |\n|---|---:|---:|---:|---:|---:|---:|"
        )
    }

    /// One Markdown table row, labelled `label`: K, minADE, minFDE, MR in percent,
    /// brier-minFDE (metres to 3 decimals), agents.
    pub fn markdown_row(&self, label: &str) -> String {
        format!(
            "| {label} | {} | {:.3} | {:.3} | {:.1} | {:.3} | {} |",
            self.k,
            self.min_ade,
            self.min_fde,
            100.0 * self.miss_rate,
            self.brier_min_fde,
            self.n_agents
        )
    }
}

impl ModeEvaluation {
    /// Adds one person.
    pub fn add(&mut self, e: &ModeErrors) {
        self.n += 1;
        self.ade += e.min_ade;
        self.fde += e.min_fde;
        self.misses += usize::from(e.missed());
        self.brier += e.brier_min_fde();
    }

    /// Adds every person of `other`.
    pub fn merge(&mut self, other: &Self) {
        self.n += other.n;
        self.ade += other.ade;
        self.fde += other.fde;
        self.misses += other.misses;
        self.brier += other.brier;
    }

    /// The means over the persons added, labelled with `k`.
    pub fn summary(&self, k: usize) -> ModeSummary {
        let n = self.n.max(1) as f64;
        ModeSummary {
            k,
            n_agents: self.n,
            min_ade: self.ade / n,
            min_fde: self.fde / n,
            miss_rate: self.misses as f64 / n,
            brier_min_fde: self.brier / n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mode(end_x: f64, confidence: f64) -> Mode {
        Mode {
            path: vec![[end_x / 2.0, 0.0], [end_x, 0.0]],
            confidence,
        }
    }

    #[test]
    fn the_best_final_mode_sets_fde_and_the_brier_term() {
        let truth = [[0.5, 0.0], [1.0, 0.0]];
        let modes = [mode(4.0, 0.7), mode(1.5, 0.3)];
        let e = mode_errors(&modes, &truth).expect("two modes");
        assert!((e.min_fde - 0.5).abs() < 1e-12);
        assert!((e.min_ade - (0.25 + 0.5) / 2.0).abs() < 1e-12);
        assert!((e.best_confidence - 0.3).abs() < 1e-12);
        assert!((e.brier_min_fde() - (0.5 + 0.49)).abs() < 1e-12);
        assert!(!e.missed());
        let far = mode_errors(&[mode(4.0, 1.0)], &truth).expect("one mode");
        assert!(far.missed() && (far.brier_min_fde() - 3.0).abs() < 1e-12);
        assert!(mode_errors(&[], &truth).is_none());
    }

    #[test]
    fn summaries_are_means_over_persons() {
        let truth = [[0.5, 0.0], [1.0, 0.0]];
        let mut ev = ModeEvaluation::default();
        ev.add(&mode_errors(&[mode(1.0, 1.0)], &truth).expect("a mode"));
        ev.add(&mode_errors(&[mode(5.0, 1.0)], &truth).expect("a mode"));
        let s = ev.summary(1);
        assert_eq!((s.k, s.n_agents), (1, 2));
        assert!((s.min_fde - 2.0).abs() < 1e-12 && (s.miss_rate - 0.5).abs() < 1e-12);
        assert!((s.brier_min_fde - 2.0).abs() < 1e-12);
    }
}
