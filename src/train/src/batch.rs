//! Training data for the SGAN family: windows with their NeuroSyM pair weights, and batches of
//! windows as time-major tensors (Social GAN's `seq_collate`).

use candle_core::{Device, Tensor};
use neurosym_core::window::SceneWindow;
use neurosym_nets::sgan::SceneIndex;
use neurosym_nets::sgan_predictor::PairWeighting;

/// A window and, for NeuroSyM models, its `(P·P, obs_len)` pair weights (computed once).
#[derive(Debug, Clone)]
pub struct Sample {
    /// The scene window (obs + pred frames).
    pub window: SceneWindow,
    /// Pair weights over the observed frames, row `i·P + j`.
    pub weights: Option<Vec<f32>>,
}

/// Attaches weights to windows.
pub fn make_samples(
    windows: Vec<SceneWindow>,
    obs_len: usize,
    weighting: Option<&PairWeighting>,
) -> anyhow::Result<Vec<Sample>> {
    windows
        .into_iter()
        .map(|window| {
            let weights = match weighting {
                Some(w) => {
                    let mut out = Vec::new();
                    w.append(window.head(obs_len), window.num_agents(), obs_len, &mut out)?;
                    Some(out)
                }
                None => None,
            };
            Ok(Sample { window, weights })
        })
        .collect()
}

/// Mean neighbour weight (i ≠ j, frames t ≥ 1) over samples: the constant of the ablation.
pub fn mean_neighbour_weight(samples: &[Sample], obs_len: usize) -> Option<f32> {
    let (mut sum, mut n) = (0f64, 0u64);
    for s in samples {
        let w = s.weights.as_ref()?;
        let p = s.window.num_agents();
        for i in 0..p {
            for j in 0..p {
                if i != j {
                    let row = &w[(i * p + j) * obs_len..(i * p + j + 1) * obs_len];
                    sum += row[1..].iter().map(|&v| v as f64).sum::<f64>();
                    n += (obs_len - 1) as u64;
                }
            }
        }
    }
    (n > 0).then(|| (sum / n as f64) as f32)
}

/// One batch as tensors, time-major.
pub struct Batch {
    /// `(obs_len, n, 2)` absolute observed positions.
    pub obs_traj: Tensor,
    /// `(obs_len, n, 2)` observed displacements.
    pub obs_rel: Tensor,
    /// `(pred_len, n, 2)` future positions.
    pub pred_gt: Tensor,
    /// `(pred_len, n, 2)` future displacements.
    pub pred_gt_rel: Tensor,
    /// `(Σ P², obs_len)` NeuroSyM weights.
    pub weights: Option<Tensor>,
    /// The scenes.
    pub scenes: SceneIndex,
}

/// Collates samples into a batch (f64 displacements cast to f32, as Social GAN's loader).
pub fn collate(
    samples: &[&Sample],
    obs_len: usize,
    pred_len: usize,
    device: &Device,
) -> anyhow::Result<Batch> {
    let sizes: Vec<usize> = samples.iter().map(|s| s.window.num_agents()).collect();
    let n: usize = sizes.iter().sum();
    let seq_len = obs_len + pred_len;
    let mut abs = vec![0f32; seq_len * n * 2];
    let mut rel = vec![0f32; seq_len * n * 2];
    let mut offset = 0;
    for s in samples {
        let w = &s.window;
        let p = w.num_agents();
        anyhow::ensure!(
            w.seq_len() == seq_len,
            "window has {} frames, expected {seq_len}",
            w.seq_len()
        );
        for t in 0..seq_len {
            for a in 0..p {
                let at = (t * n + offset + a) * 2;
                let (q, d) = (w.pos(t, a), w.rel(t, a));
                abs[at] = q[0] as f32;
                abs[at + 1] = q[1] as f32;
                rel[at] = d[0] as f32;
                rel[at + 1] = d[1] as f32;
            }
        }
        offset += p;
    }
    let abs = Tensor::from_vec(abs, (seq_len, n, 2), device)?;
    let rel = Tensor::from_vec(rel, (seq_len, n, 2), device)?;
    let weights = if samples.iter().all(|s| s.weights.is_some()) && !samples.is_empty() {
        let all: Vec<f32> = samples
            .iter()
            .filter_map(|s| s.weights.as_deref())
            .flatten()
            .copied()
            .collect();
        let rows = all.len() / obs_len;
        Some(Tensor::from_vec(all, (rows, obs_len), device)?)
    } else {
        None
    };
    Ok(Batch {
        obs_traj: abs.narrow(0, 0, obs_len)?,
        obs_rel: rel.narrow(0, 0, obs_len)?,
        pred_gt: abs.narrow(0, obs_len, pred_len)?,
        pred_gt_rel: rel.narrow(0, obs_len, pred_len)?,
        weights,
        scenes: SceneIndex::from_sizes(&sizes, device)?,
    })
}

/// Scenes of a training set in shuffled epochs; restarts (reshuffles) when exhausted, like
/// PyTorch's `DataLoader(shuffle=True)` re-iterated by Social GAN's loop. The last batch of an epoch
/// may be smaller.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Loader {
    /// Scenes per batch.
    pub batch_size: usize,
    /// Current epoch's permutation.
    pub order: Vec<u32>,
    /// Next position in `order`.
    pub pos: usize,
    /// Epochs started.
    pub epoch: u64,
}

impl Loader {
    /// A loader over `n` samples; the first permutation is drawn on the first batch.
    pub fn new(n: usize, batch_size: usize) -> Self {
        Self {
            batch_size,
            order: (0..n as u32).collect(),
            pos: n,
            epoch: 0,
        }
    }

    /// Indices of the next batch.
    pub fn next_batch(&mut self, rng: &mut neurosym_core::rng::Rng) -> Vec<usize> {
        if self.pos >= self.order.len() {
            rng.shuffle(&mut self.order);
            self.pos = 0;
            self.epoch += 1;
        }
        let end = (self.pos + self.batch_size).min(self.order.len());
        let out = self.order[self.pos..end]
            .iter()
            .map(|&i| i as usize)
            .collect();
        self.pos = end;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use neurosym_core::rng::Rng;

    #[test]
    fn loader_visits_every_sample_once_per_epoch() {
        let mut l = Loader::new(10, 4);
        let mut rng = Rng::new(0);
        let mut seen: Vec<usize> = Vec::new();
        let sizes: Vec<usize> = (0..3)
            .map(|_| {
                let b = l.next_batch(&mut rng);
                seen.extend(&b);
                b.len()
            })
            .collect();
        assert_eq!(sizes, vec![4, 4, 2]);
        seen.sort_unstable();
        assert_eq!(seen, (0..10).collect::<Vec<_>>());
        assert_eq!(l.epoch, 1);
        l.next_batch(&mut rng);
        assert_eq!(l.epoch, 2);
    }
}
