//! The arithmetic the fast path performs for one scene, for reporting achieved GFLOP/s.

use crate::sgan::{Pooling, SganConfig};

/// Work of one fast forward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FlopCount {
    /// Floating-point operations: a multiply-add counts 2, an add, subtract or multiply 1; ReLU and
    /// max (comparisons) and the LSTM's σ / tanh are not counted here.
    pub flops: u64,
    /// σ and tanh evaluations of the LSTM cells (each a rational function of about 13
    /// multiply-adds in this implementation, the five of a unit sharing two divisions; not
    /// included in `flops`).
    pub transcendentals: u64,
}

impl std::ops::Add for FlopCount {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            flops: self.flops + o.flops,
            transcendentals: self.transcendentals + o.transcendentals,
        }
    }
}

/// The sizes both counts read from a config, as `u64`: `[T, L, embedding, encoder h, decoder h,
/// pooling H, bottleneck B, context MLP M]`.
fn dims(cfg: &SganConfig) -> [u64; 8] {
    [
        cfg.obs_len,
        cfg.pred_len,
        cfg.embedding_dim,
        cfg.encoder_h_dim_g,
        cfg.decoder_h_dim_g,
        cfg.pool_mlp_dim,
        cfg.bottleneck_dim,
        cfg.mlp_dim,
    ]
    .map(|x| x as u64)
}

/// The operations [`super::FastSgan::forward`] performs for one scene of `agents` agents and
/// `samples` samples, with all `cfg.pred_len` decoder steps (the count follows the code: folded
/// input layers, factorised pooling, step-0 gates split into an agent and a sample part).
///
/// Per scene (P agents, K samples, T = obs_len, L = pred_len, h = hidden sizes, H = pool_mlp_dim,
/// B = bottleneck, C = context width, D = noise_dim, M = mlp_dim):
/// - encoder: `P·(T·4h·2·2 + (T−1)·h·4h·2)` plus the cell's `4h`-per-unit arithmetic;
/// - SGAN pooling: `P·(2 + H·(2·2 + 1 + 2h))` for u and v, then `P²·(3H + 2·H·B)` per pair (the
///   pair kernel forms `u_j − v_i` as a multiply-add);
///   NeuroSyM pooling (`fast::neurosym_pool`): `P·(2T + 2hH + (T−1)·4H + H)` for the positions,
///   `H W1_hᵀ`, the per-agent sums S and the ego term, `P²·(3H + 2·H·B)` per pair, and
///   `P·(3H + 6H + 2)` for the self pairs (weight 1 at step 0: one step added). A pair whose weight
///   changes within the window adds `6H + 2` per step that differs: that depends on the data and is
///   not counted;
/// - context MLP: `P·2·(M·(h + B) + C·M)`; decoder step-0 gates: `P·(2·4h·2 + 2·C·4h) + K·2·D·4h`
///   and `K·P·4h` adds;
/// - decoder: `K·P·((L−1)·2·h·4h + L·(2·2h + 2))` plus the cell's arithmetic;
/// - LSTM cell: 4 FLOPs per unit and step (`f c`, `i g`, their sum, `o tanh c`), 5 σ/tanh;
/// - output: 2 f64 adds per row and step.
pub fn flops_per_scene(cfg: &SganConfig, agents: usize, samples: usize) -> FlopCount {
    let (p, k) = (agents as u64, samples as u64);
    let [t, l, _, he, hd, hid, bott, mlp] = dims(cfg);
    let c = cfg.context_out_dim() as u64;
    let d = cfg.noise_dim as u64;
    let cell = |units: u64, steps: u64| FlopCount {
        flops: 4 * units * steps,
        transcendentals: 5 * units * steps,
    };
    let enc = FlopCount {
        flops: p * (t * 4 * he * 2 * 2 + (t - 1) * he * 4 * he * 2),
        transcendentals: 0,
    } + cell(p * he, t);
    let (pool, b) = match cfg.pooling {
        Pooling::None => (0, 0),
        Pooling::PoolNet => (
            p * (2 + hid * (2 * 2 + 1 + 2 * he)) + p * p * (3 * hid + 2 * hid * bott),
            bott,
        ),
        Pooling::NeuroSym => (
            p * (2 * t + 2 * he * hid + (t - 1) * 4 * hid + hid)
                + p * p * (3 * hid + 2 * hid * bott)
                + p * (9 * hid + 2),
            bott,
        ),
    };
    let ctx = p * 2 * (mlp * (he + b) + c * mlp);
    let step0 = p * (2 * 4 * hd * 2 + 2 * c * 4 * hd) + k * 2 * d * 4 * hd + k * p * 4 * hd;
    let dec = FlopCount {
        flops: k * p * ((l - 1) * 2 * hd * 4 * hd + l * (2 * 2 * hd + 2)),
        transcendentals: 0,
    } + cell(k * p * hd, l);
    let out = k * p * l * 2;
    enc + dec
        + FlopCount {
            flops: pool + ctx + step0 + out,
            transcendentals: 0,
        }
}

/// The operations of one [`super::FastGeneratorStep::step`] on scenes of `sizes` agents with
/// `samples` samples each, when the pooling backward went through `pool_pairs` distinct pairs
/// ([`super::StepOutput::pool_pairs`]).
///
/// The count follows the code: the K-sample forward of [`flops_per_scene`] (its encoder replaced
/// by the unfolded one the step keeps states of: input embedding, `W_ih`, `W_hh`), the winners'
/// decoder again unfolded (`W_ih`, `W_hh`, `hidden2pos` and the embedding per step), and the
/// backward of each layer at twice its forward (the weight gradient and the input gradient);
/// the pooling backward per pair recomputes the first layer (`2·3S·H`), then `W2`'s two
/// gradients (`4·H·B`) and `Vᵀ`'s (`2·3S·H`), S the steps it reads; per agent `H W1_hᵀ`, its
/// gradient and the encoder-state gradient (`3·2·h·H`). The LSTM backward re-evaluates the
/// cell's five σ / tanh per unit and step.
pub fn train_step_flops(
    cfg: &SganConfig,
    sizes: &[usize],
    samples: usize,
    pool_pairs: usize,
) -> FlopCount {
    let n: u64 = sizes.iter().map(|&p| p as u64).sum();
    let [t, l, emb, he, hd, hid, bott, mlp] = dims(cfg);
    let cin = cfg.context_in_dim() as u64;
    let cout = cfg.context_out_dim() as u64;
    let forward = sizes.iter().fold(FlopCount::default(), |acc, &p| {
        acc + flops_per_scene(cfg, p, samples)
    });
    let enc_folded = n * (t * 4 * he * 2 * 2 + (t - 1) * he * 4 * he * 2);
    let enc_step = 2 * 2 * emb + 2 * emb * 4 * he + 2 * he * 4 * he;
    let dec_step = 2 * 2 * emb + 2 * emb * 4 * hd + 2 * hd * 4 * hd + 2 * hd * 2;
    let tape = n * (t * enc_step + l * dec_step) - enc_folded;
    let ctx = n * 2 * (mlp * cin + cout * mlp);
    let steps = match cfg.pooling {
        Pooling::PoolNet => 1,
        _ => t,
    };
    let pool = match cfg.pooling {
        Pooling::None => 0,
        _ => pool_pairs as u64 * hid * (4 * 3 * steps + 4 * bott) + n * 3 * 2 * he * hid,
    };
    let backward = 2 * (n * (t * enc_step + l * dec_step)) + 2 * ctx + pool;
    let cells = 5 * n * (t * he + l * hd);
    forward
        + FlopCount {
            flops: tape + backward,
            transcendentals: cells * 2,
        }
}
