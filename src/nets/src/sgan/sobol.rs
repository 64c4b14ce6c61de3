//! Normal noise vectors from an Owen-scrambled Sobol sequence ([`NoiseDraws::Sobol`]).
//!
//! Sample `k` of a job is point `k` of the sequence `sobol_burley` gives for the job's seed; its
//! dimensions are paired, `(2i, 2i + 1)`, and mapped to two normals with Box–Muller
//! (`r = √(−2 ln(1 − u))`, angle `2π v`), an odd last dimension with the cosine alone. Every
//! point is uniform on the unit cube, so every vector is N(0, I) as in SGAN; what changes is that
//! the K vectors of one forecast are stratified (any power-of-two prefix is a (t, m, s)-net), so a
//! best-of-K or a mode's share depends less on luck. The sequence has 2¹⁶ points per seed; later
//! samples continue on the next seed's sequence (independent of the first).
//!
//! [`NoiseDraws::Sobol`]: super::config::NoiseDraws::Sobol

use std::f64::consts::TAU;

use neurosym_core::rng::{GOLDEN_GAMMA, mix64};

/// Points per scrambled sequence (`sobol_burley`'s limit).
const POINTS_PER_SEED: usize = 1 << 16;

/// The 32-bit scramble seed of a job seed and sequence `block` (SplitMix64's mix, folded).
fn scramble_seed(seed: u64, block: u64) -> u32 {
    let z = mix64(seed ^ block.wrapping_mul(GOLDEN_GAMMA));
    (z ^ (z >> 32)) as u32
}

/// Fills `out` (one noise vector, `noise_dim` long) with sample `sample` of the job seeded `seed`.
pub fn fill_normal(seed: u64, sample: usize, out: &mut [f32]) {
    let index = (sample % POINTS_PER_SEED) as u32;
    let block_seed = scramble_seed(seed, (sample / POINTS_PER_SEED) as u64);
    let u = |d: usize| f64::from(sobol_burley::sample(index, d as u32, block_seed));
    for (pair, z) in out.chunks_mut(2).enumerate() {
        let r = (-2.0 * (1.0 - u(2 * pair)).ln()).sqrt();
        let angle = TAU * u(2 * pair + 1);
        z[0] = (r * angle.cos()) as f32;
        if let Some(second) = z.get_mut(1) {
            *second = (r * angle.sin()) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn draws(seed: u64, n: usize, dim: usize) -> Vec<Vec<f32>> {
        (0..n)
            .map(|k| {
                let mut z = vec![0.0; dim];
                fill_normal(seed, k, &mut z);
                z
            })
            .collect()
    }

    #[test]
    fn draws_are_reproducible_and_depend_on_the_seed() {
        assert_eq!(draws(7, 16, 8), draws(7, 16, 8));
        assert_ne!(draws(7, 16, 8), draws(8, 16, 8));
        assert!(draws(7, 16, 8).iter().flatten().all(|z| z.is_finite()));
    }

    /// Moments of 4,096 vectors are those of N(0, I) to well within Monte Carlo error.
    #[test]
    fn draws_are_standard_normal() {
        let z = draws(3, 4096, 8);
        for d in 0..8 {
            let x: Vec<f64> = z.iter().map(|v| f64::from(v[d])).collect();
            let mean = x.iter().sum::<f64>() / x.len() as f64;
            let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / x.len() as f64;
            assert!(mean.abs() < 0.03, "dim {d}: mean {mean}");
            assert!((var - 1.0).abs() < 0.06, "dim {d}: variance {var}");
        }
    }

    /// The point of the scrambled set: in 64 draws each uniform coordinate lands in each half of
    /// [0, 1) exactly 32 times (a net), where independent draws miss 32 by ~3 on average. Seen
    /// through Box–Muller: half the pairs lie inside the median radius √(2 ln 2) (the even
    /// coordinate below ½), half have a positive sine (the odd coordinate below ½).
    #[test]
    fn a_power_of_two_prefix_is_stratified() {
        let median_radius = (2.0 * 2f64.ln()).sqrt();
        for seed in 0..5 {
            let z = draws(seed, 64, 8);
            for pair in 0..4 {
                let (x, y) = (2 * pair, 2 * pair + 1);
                let inside = z
                    .iter()
                    .filter(|v| f64::from(v[x]).hypot(f64::from(v[y])) < median_radius)
                    .count();
                let upper = z.iter().filter(|v| v[y] > 0.0).count();
                assert_eq!((inside, upper), (32, 32), "seed {seed}, pair {pair}");
            }
        }
    }

    #[test]
    fn an_odd_dimension_and_samples_past_one_sequence_are_drawn() {
        let mut z = [0.0f32; 3];
        fill_normal(1, POINTS_PER_SEED + 5, &mut z);
        assert!(z.iter().all(|v| v.is_finite()) && z.iter().any(|v| *v != 0.0));
    }
}
