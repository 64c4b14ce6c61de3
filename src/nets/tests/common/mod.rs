//! Helpers shared by the integration tests: a seeded random source and random tensors.

#![allow(dead_code)]

use candle_core::{Device, Tensor};
use candle_nn::VarMap;

pub type TestResult<T = ()> = std::result::Result<T, Box<dyn std::error::Error>>;

/// A tiny seeded xorshift64* generator (candle's CPU RNG cannot be seeded).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// U(0, 1).
    pub fn uniform(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// U(lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.uniform()
    }

    /// N(0, 1) (Box–Muller).
    pub fn normal(&mut self) -> f32 {
        let u1 = self.uniform().max(1e-7);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f32::consts::PI * u2).cos()
    }

    pub fn uniform_vec(&mut self, len: usize, lo: f32, hi: f32) -> Vec<f32> {
        (0..len).map(|_| self.range(lo, hi)).collect()
    }

    pub fn normal_vec(&mut self, len: usize, std: f32) -> Vec<f32> {
        (0..len).map(|_| std * self.normal()).collect()
    }

    /// A tensor of the given shape with entries U(lo, hi).
    pub fn uniform_tensor(&mut self, dims: &[usize], lo: f32, hi: f32) -> TestResult<Tensor> {
        let len = dims.iter().product();
        Ok(Tensor::from_vec(
            self.uniform_vec(len, lo, hi),
            dims,
            &Device::Cpu,
        )?)
    }

    /// A tensor of the given shape with entries N(0, std²).
    pub fn normal_tensor(&mut self, dims: &[usize], std: f32) -> TestResult<Tensor> {
        let len = dims.iter().product();
        Ok(Tensor::from_vec(
            self.normal_vec(len, std),
            dims,
            &Device::Cpu,
        )?)
    }
}

/// Overwrites every variable of `varmap` (in name order) with seeded values: 2-D weights
/// U(±√(6 / fan_in)) (Kaiming-uniform scale), 1-D tensors U(±1/√len). Makes tests deterministic.
pub fn reseed(varmap: &VarMap, seed: u64) -> TestResult {
    reseed_with(varmap, seed, |_, dims| uniform_bound(dims))
}

/// The bound of [`reseed`]'s U(±bound) for a tensor of `dims`: √(6 / fan_in) for 2-D weights,
/// 1/√len for 1-D tensors, 0.1 otherwise.
pub fn uniform_bound(dims: &[usize]) -> f32 {
    match dims {
        [_, fan_in] => (6.0 / *fan_in as f32).sqrt(),
        [len] => 1.0 / (*len as f32).sqrt(),
        _ => 0.1,
    }
}

/// Overwrites every variable of `varmap` (in name order, one seeded stream) with values
/// U(±`bound(name, dims)`).
pub fn reseed_with(
    varmap: &VarMap,
    seed: u64,
    bound: impl Fn(&str, &[usize]) -> f32,
) -> TestResult {
    let mut rng = Rng::new(seed);
    let data = varmap.data().lock().map_err(|e| e.to_string())?;
    let mut names: Vec<&String> = data.keys().collect();
    names.sort();
    for name in names {
        let var = &data[name];
        let dims = var.dims().to_vec();
        let bound = bound(name, &dims);
        var.set(&rng.uniform_tensor(&dims, -bound, bound)?)?;
    }
    Ok(())
}

/// Random observations for a batch with `n` agents: absolute `(T, n, 2)` positions from a random walk
/// and their displacements (`rel[0] = 0`).
pub fn random_walk(rng: &mut Rng, t_len: usize, n: usize) -> TestResult<(Tensor, Tensor)> {
    let mut abs = vec![0f32; t_len * n * 2];
    let mut rel = vec![0f32; t_len * n * 2];
    for a in 0..n {
        let (mut x, mut y) = (rng.range(-5.0, 5.0), rng.range(-5.0, 5.0));
        let (vx, vy) = (rng.range(-0.5, 0.5), rng.range(-0.5, 0.5));
        for t in 0..t_len {
            let (dx, dy) = if t == 0 {
                (0.0, 0.0)
            } else {
                (vx + 0.05 * rng.normal(), vy + 0.05 * rng.normal())
            };
            x += dx;
            y += dy;
            let i = (t * n + a) * 2;
            abs[i] = x;
            abs[i + 1] = y;
            rel[i] = dx;
            rel[i + 1] = dy;
        }
    }
    let dev = Device::Cpu;
    Ok((
        Tensor::from_vec(abs, (t_len, n, 2), &dev)?,
        Tensor::from_vec(rel, (t_len, n, 2), &dev)?,
    ))
}

/// Max abs difference of two same-shape tensors.
pub fn max_abs_diff(a: &Tensor, b: &Tensor) -> TestResult<f32> {
    if a.dims() != b.dims() {
        return Err(format!("shape {:?} vs {:?}", a.dims(), b.dims()).into());
    }
    Ok((a - b)?.abs()?.flatten_all()?.max(0)?.to_scalar::<f32>()?)
}

/// NeuroSyM pair weights `(Σ P², T)` in pair-row order: 1 on the self pairs, 0 at t = 0 for the others,
/// U(0, 1) after.
pub fn neurosym_weights(rng: &mut Rng, sizes: &[usize], t_len: usize) -> TestResult<Tensor> {
    let mut w = Vec::new();
    for &p in sizes {
        for i in 0..p {
            for j in 0..p {
                for t in 0..t_len {
                    w.push(if i == j {
                        1.0
                    } else if t == 0 {
                        0.0
                    } else {
                        rng.uniform()
                    });
                }
            }
        }
    }
    let rows = w.len() / t_len;
    Ok(Tensor::from_vec(w, (rows, t_len), &Device::Cpu)?)
}

/// The variables of `varmap` as tensors under their names (the current values, shared storage).
pub fn varmap_tensors(varmap: &VarMap) -> TestResult<std::collections::HashMap<String, Tensor>> {
    Ok(varmap
        .data()
        .lock()
        .map_err(|e| e.to_string())?
        .iter()
        .map(|(k, v)| (k.clone(), v.as_tensor().clone()))
        .collect())
}
