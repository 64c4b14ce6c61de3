//! The batch layout both SGAN-family predictors share (the candle [`SganPredictor`] and the fast
//! path's [`FastSganPredictor`]), so that they predict the same function by construction:
//!
//! - [`pack_observations`]: the jobs' observed positions and per-step displacements, time-major
//!   over all their agents, and the NeuroSyM pair weights;
//! - [`draw_noise`]: a job's noise, one `noise_dim` vector per sample in sample order, from
//!   `Rng::new(seed)` or the job's scrambled Sobol set ([`NoiseDraws`]) (global mix: the vector
//!   is shared by the scene's agents), so a forecast does not depend on what it was batched
//!   with;
//! - [`accumulate`]: predicted displacements summed, in f64, from each agent's last observed
//!   position.
//!
//! Decoder rows are job-major, then sample, then agent, in both predictors.
//!
//! [`SganPredictor`]: crate::sgan_predictor::SganPredictor
//! [`FastSganPredictor`]: crate::fast::FastSganPredictor

use neurosym_core::rng::Rng;
use neurosym_core::track::Point;

use super::config::NoiseDraws;
use super::neurosym_pool::PairWeighting;
use super::sobol;
use crate::Result;
use crate::predictor::{PredictJob, PredictOptions, Prediction, PreparedScene};

/// One prediction per job, with the job's samples and horizon and no agents; the live jobs'
/// entries are replaced by [`accumulate`]'s.
pub fn empty_predictions(jobs: &[PredictJob<'_>]) -> Vec<Prediction> {
    jobs.iter()
        .map(|j| Prediction {
            samples: j.options.samples,
            horizon: j.options.horizon,
            ..Prediction::default()
        })
        .collect()
}

/// Writes the observations of `jobs[live]` into `abs` and `rel`, both `(obs_len, n, 2)`
/// time-major over the live jobs' `n` agents (resized here), and, with a `weighting`, their
/// pair weights into `weights` (cleared first). Displacements are computed in f64 (0 at t = 0,
/// as the SGAN loader makes them) and then cast.
pub fn pack_observations(
    jobs: &[PredictJob<'_>],
    live: &[usize],
    obs_len: usize,
    weighting: Option<&PairWeighting>,
    abs: &mut Vec<f32>,
    rel: &mut Vec<f32>,
    weights: &mut Vec<f32>,
) -> Result<()> {
    let n: usize = live.iter().map(|&i| jobs[i].scene.num_agents).sum();
    abs.clear();
    abs.resize(obs_len * n * 2, 0.0);
    rel.clear();
    rel.resize(obs_len * n * 2, 0.0);
    weights.clear();
    let mut offset = 0;
    for &i in live {
        let s = jobs[i].scene;
        let p = s.num_agents;
        for t in 0..obs_len {
            for a in 0..p {
                let at = (t * n + offset + a) * 2;
                let q = s.positions[t * p + a];
                let d = if t == 0 {
                    [0.0, 0.0]
                } else {
                    let prev = s.positions[(t - 1) * p + a];
                    [q[0] - prev[0], q[1] - prev[1]]
                };
                abs[at] = q[0] as f32;
                abs[at + 1] = q[1] as f32;
                rel[at] = d[0] as f32;
                rel[at + 1] = d[1] as f32;
            }
        }
        if let Some(w) = weighting {
            w.append(&s.positions, p, obs_len, weights)?;
        }
        offset += p;
    }
    Ok(())
}

/// Appends a job's noise to `out`: `options.samples` vectors of `noise_dim` in sample order,
/// N(0, `std`²), drawn as `draws` says from `options.seed` (`Rng::new(seed)`, or the seed's
/// scrambled Sobol set).
pub fn draw_noise(
    options: PredictOptions,
    noise_dim: usize,
    (std, draws): (f32, NoiseDraws),
    out: &mut Vec<f32>,
) {
    let mut rng = Rng::new(options.seed);
    for k in 0..options.samples {
        let start = out.len();
        out.resize(start + noise_dim, 0.0);
        match draws {
            NoiseDraws::Iid => rng.fill_normal_f32(&mut out[start..]),
            NoiseDraws::Sobol => sobol::fill_normal(options.seed, k, &mut out[start..]),
        }
        if std != 1.0 {
            out[start..].iter_mut().for_each(|z| *z *= std);
        }
    }
}

/// The prediction of one job whose decoder rows start at `first_row` (sample-major, then agent):
/// `rel(row, t)` is row `row`'s displacement at step t, summed in f64 from the agent's last
/// observed position for `min(horizon, pred_len)` steps. Returns it and the job's next row.
pub fn accumulate(
    scene: &PreparedScene,
    options: PredictOptions,
    pred_len: usize,
    first_row: usize,
    rel: impl Fn(usize, usize) -> [f32; 2],
) -> (Prediction, usize) {
    let p = scene.num_agents;
    let last = &scene.positions[(scene.obs_len - 1) * p..][..p];
    let steps = options.horizon.min(pred_len);
    let mut positions: Vec<Point> = vec![[0.0; 2]; options.samples * options.horizon * p];
    let mut row = first_row;
    for k in 0..options.samples {
        for (a, &start) in last.iter().enumerate() {
            let mut pos = start;
            for t in 0..steps {
                let d = rel(row, t);
                pos = [pos[0] + d[0] as f64, pos[1] + d[1] as f64];
                positions[(k * options.horizon + t) * p + a] = pos;
            }
            row += 1;
        }
    }
    let prediction = Prediction {
        samples: options.samples,
        horizon: options.horizon,
        num_agents: p,
        positions,
    };
    (prediction, row)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_noise_std_scales_the_same_draws() {
        let options = PredictOptions {
            samples: 3,
            horizon: 12,
            seed: 42,
        };
        let (mut unit, mut scaled) = (Vec::new(), Vec::new());
        draw_noise(options, 8, (1.0, NoiseDraws::Iid), &mut unit);
        draw_noise(options, 8, (0.5, NoiseDraws::Iid), &mut scaled);
        assert_eq!(unit.len(), 24);
        assert!(unit.iter().any(|z| *z != 0.0));
        for (u, s) in unit.iter().zip(&scaled) {
            assert_eq!(*s, u * 0.5);
        }
    }
}
