//! The winning samples of a training step: per scene the sample with the least summed squared
//! displacement error (SGAN's variety loss), and with a per-agent term each agent's own best
//! sample; the rows the winners' decode runs and the loss value.

use super::TrainBatch;

/// The weights of the loss a step minimises:
/// `l2 × (scene variety loss + agent × per-agent variety loss)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LossWeights {
    /// `--l2-weight`: the variety loss's weight (SGAN's `l2_loss_weight`).
    pub l2: f64,
    /// `--agent-variety-weight`: the per-agent term relative to the scene one (0 = off, SGAN).
    pub agent: f64,
}

impl LossWeights {
    /// SGAN's loss: the scene variety loss × `l2`, no per-agent term.
    pub fn scene(l2: f64) -> Self {
        Self { l2, agent: 0.0 }
    }
}

/// One row of the winners' decode: an agent, the noise it decodes with and the weight of its
/// squared error in the loss's gradient.
#[derive(Debug, Clone, Copy)]
pub(super) struct Row {
    /// The agent (index into the batch).
    pub agent: usize,
    /// The noise vector: index `scene · K + sample` into the batch's noise.
    pub noise: usize,
    /// d(loss)/d(squared error) of this row: `2 × l2 × weight / (P · pred_len)`, the 2 of the
    /// square's derivative folded in.
    pub scale: f32,
}

/// Picks the winners of every scene (the first sample with the least error, as torch.min) and,
/// when `w.agent > 0`, of every agent; fills `rows` (the scene winners' rows, one per agent, then
/// the agents' own) and returns the scene winners and the loss. `all` is `(rows, steps, 2)`, rows
/// ordered scene, sample, agent; errors are summed in f32 as candle's `l2_loss_samples`.
pub(super) fn pick_winners(
    all: &[f32],
    batch: &TrainBatch<'_>,
    steps: usize,
    w: LossWeights,
    loss: &mut Vec<f64>,
    rows: &mut Vec<Row>,
) -> (Vec<usize>, f64) {
    let n: usize = batch.sizes.iter().sum();
    let k = batch.samples;
    rows.clear();
    let mut own: Vec<Row> = Vec::new();
    let mut winners = Vec::with_capacity(batch.sizes.len());
    let (mut row, mut first, mut scene_total, mut agent_total) = (0, 0, 0f64, 0f64);
    for (sc, &sz) in batch.sizes.iter().enumerate() {
        let mut best_own = vec![(f32::INFINITY, 0); sz];
        loss.clear();
        for j in 0..k {
            let mut scene = 0f32;
            for (a, best) in best_own.iter_mut().enumerate() {
                let e = squared_error(&all[row * steps * 2..][..steps * 2], batch, n, first + a);
                if e < best.0 {
                    *best = (e, j);
                }
                scene += e;
                row += 1;
            }
            loss.push(scene as f64);
        }
        let best = (0..k).fold(0, |b, j| if loss[j] < loss[b] { j } else { b });
        let denom = (sz * steps) as f64;
        scene_total += loss[best] / denom;
        winners.push(best);
        let scale = |weight: f64| (2.0 * w.l2 * weight / denom) as f32;
        rows.extend((0..sz).map(|a| Row {
            agent: first + a,
            noise: sc * k + best,
            scale: scale(1.0),
        }));
        if w.agent > 0.0 {
            agent_total += best_own.iter().map(|b| b.0).sum::<f32>() as f64 / denom;
            own.extend(best_own.iter().enumerate().map(|(a, b)| Row {
                agent: first + a,
                noise: sc * k + b.1,
                scale: scale(w.agent),
            }));
        }
        first += sz;
    }
    rows.extend(own);
    (winners, w.l2 * (scene_total + w.agent * agent_total))
}

/// The summed squared error of one decoded row `r` `(steps, 2)` against agent `a`'s truth.
fn squared_error(r: &[f32], batch: &TrainBatch<'_>, n: usize, a: usize) -> f32 {
    let mut e = 0f32;
    for (t, p) in r.chunks_exact(2).enumerate() {
        let at = (t * n + a) * 2;
        let (dx, dy) = (p[0] - batch.pred_rel[at], p[1] - batch.pred_rel[at + 1]);
        e += dx * dx + dy * dy;
    }
    e
}
