//! The DA-RNN network (spec §8.5). B batch, N = 2·n* series, T observed frames, m encoder and p
//! decoder hidden sizes, H predicted steps. All weights are shared across steps.
//!
//! ```text
//! Encoder, t = 1..T:
//!   e_t^k = v_e^T tanh(W_e [h_{t-1}; s_{t-1}] + U_e x^k)      x^k in R^T, k = 1..N
//!   e_t^k <- alpha^k(t) * e_t^k                                # NeuroSyM only, before the softmax
//!   e_t^k  = -1e9 for padded members                           # exp underflows to exactly 0
//!   a_t = softmax_k(e_t);   (h_t, s_t) = LSTM_enc((h_{t-1}, s_{t-1}), a_t ⊙ x_t)
//! TempAttn(d, s) = sum_i softmax_i(v_d^T tanh(W_d [d; s] + U_d h_i)) h_i
//! Input(y, ctx)  = W~ [y; ctx] + b~                            # 2 outputs
//! Head(d, ctx)   = V (W [d; ctx] + b_w) + b_v                  # two linear layers
//! Decoder: (d, s) = 0; for t = 1..T-1: ctx = TempAttn(d, s); (d, s) = LSTM_dec((d, s), Input(y_t, ctx))
//!   ctx = TempAttn(d, s); yhat_1 = Head(d, ctx)
//!   for k = 1..H-1: (d, s) = LSTM_dec((d, s), Input(yhat_k, ctx)); ctx = TempAttn(d, s); yhat_{k+1} = Head(d, ctx)
//! With a prior (displacement encoding, [`super::encoding`]): yhat_k = prior_k + Head(d, ctx), and
//! the rollout feeds back that sum.
//! ```
//!
//! Layer sizes (as the TF original, §8.3): W_e (2m → T, bias), U_e (T → T, no bias), v_e (T → 1,
//! bias); W_d (2p → m, bias), U_d (m → m, no bias), v_d (m → 1, bias); W~ (2 + m → 2); W (p + m →
//! p), V (p → 2). Without input attention the encoder reads x_t unchanged and the `enc.attn.*`
//! weights do not exist. The LSTMs are [`crate::sgan::lstm::Lstm`] (PyTorch layout, feature-major
//! cell state `(features, B)`).
//!
//! Tensor names: `enc.attn.{w_e,u_e,v_e}.*`, `enc.lstm.*`, `dec.attn.{w_d,u_d,v_d}.*`, `dec.lstm.*`,
//! `dec.input.*`, `dec.head.{w,v}.*`. The encoder group (`enc.`) and the decoder group (`dec.`) have
//! separate optimisers in training.

use candle_core::{D, Device, Tensor};
use candle_nn::{Linear, Module, VarBuilder};
use neurosym_core::cluster::ClusterWindow;

use super::DarnnConfig;
use super::encoding::{EncodedWindow, prior_tensor};
use crate::sgan::lstm::Lstm;
use crate::{Error, Result};

/// Score given to padded series before the softmax; `exp` of it (after the max shift) is exactly 0
/// in f32.
const MASKED_SCORE: f64 = -1e9;

/// The inputs of a batch, in the network's units ([`super::Encoding`]).
#[derive(Debug, Clone)]
pub struct DarnnBatch {
    /// Series, (B, N, T).
    pub x: Tensor,
    /// Alpha, (B, N, T).
    pub alpha: Tensor,
    /// Mask, (B, N): 1 real, 0 padding.
    pub mask: Tensor,
    /// Centre history y_1..y_{T-1}, (B, T − 1, 2).
    pub y_hist: Tensor,
    /// Targets, (B, H, 2), when the windows have them.
    pub target: Option<Tensor>,
    /// The prior the decoder's output is added to, (B, H, 2) at the model's H; `None`: the output
    /// is the prediction (absolute encoding).
    pub prior: Option<Tensor>,
}

impl DarnnBatch {
    /// Stacks windows cut for `cfg` (N series, T frames; targets if every window has H of them),
    /// encoded as `cfg.encoding` says.
    pub fn from_windows(
        windows: &[&ClusterWindow],
        cfg: &DarnnConfig,
        dev: &Device,
    ) -> Result<Self> {
        let (b, n, t, h) = (windows.len(), cfg.n_series(), cfg.obs_len, cfg.pred_len);
        for w in windows {
            if w.x.len() != n * t
                || w.alpha.len() != n * t
                || w.mask.len() != n
                || w.y_hist.len() != (t - 1) * 2
                || w.observed.len() != t
            {
                return Err(Error::Input(format!(
                    "window of centre {} at {} does not fit N {n}, T {t}",
                    w.centre_id, w.start
                )));
            }
        }
        let encoded = windows
            .iter()
            .map(|w| cfg.encoding.encode(w, h))
            .collect::<Result<Vec<EncodedWindow>>>()?;
        let cat = |f: &dyn Fn(&EncodedWindow) -> &[f32]| -> Vec<f32> {
            encoded.iter().flat_map(|w| f(w).iter().copied()).collect()
        };
        let raw = |f: &dyn Fn(&ClusterWindow) -> &[f32]| -> Vec<f32> {
            windows.iter().flat_map(|w| f(w).iter().copied()).collect()
        };
        let target = if encoded.iter().all(|w| w.target.len() == h * 2) && b > 0 {
            Some(Tensor::from_vec(cat(&|w| &w.target), (b, h, 2), dev)?)
        } else {
            None
        };
        Ok(Self {
            x: Tensor::from_vec(cat(&|w| &w.x), (b, n, t), dev)?,
            alpha: Tensor::from_vec(raw(&|w| &w.alpha), (b, n, t), dev)?,
            mask: Tensor::from_vec(raw(&|w| &w.mask), (b, n), dev)?,
            y_hist: Tensor::from_vec(cat(&|w| &w.y_hist), (b, t - 1, 2), dev)?,
            target,
            prior: prior_tensor(&encoded, h, dev)?,
        })
    }
}

/// A forward's outputs.
#[derive(Debug, Clone)]
pub struct DarnnOutput {
    /// Predictions, (B, H, 2).
    pub pred: Tensor,
    /// Input attention a_t per encoder step, T tensors of (B, N); empty without input attention.
    pub input_attention: Vec<Tensor>,
    /// Temporal attention β per decoder step (T − 1 + H of them), each (B, T).
    pub temporal_attention: Vec<Tensor>,
}

struct InputAttention {
    w_e: Linear,
    u_e: Linear,
    v_e: Linear,
}

struct TemporalAttention {
    w_d: Linear,
    u_d: Linear,
    v_d: Linear,
}

/// The DA-RNN / NeuroSyM DA-RNN.
pub struct Darnn {
    cfg: DarnnConfig,
    input_attn: Option<InputAttention>,
    enc_lstm: Lstm,
    temp_attn: TemporalAttention,
    dec_lstm: Lstm,
    input: Linear,
    head_w: Linear,
    head_v: Linear,
}

impl std::fmt::Debug for Darnn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Darnn").field("cfg", &self.cfg).finish()
    }
}

fn linear(in_dim: usize, out_dim: usize, bias: bool, vb: VarBuilder) -> Result<Linear> {
    let w = vb.get((out_dim, in_dim), "weight")?;
    let b = if bias {
        Some(vb.get(out_dim, "bias")?)
    } else {
        None
    };
    Ok(Linear::new(w, b))
}

impl Darnn {
    /// Loads or creates the network under `vb` (names in the module docs).
    pub fn new(cfg: &DarnnConfig, vb: VarBuilder) -> Result<Self> {
        cfg.validate()?;
        let (n, t, m, p) = (cfg.n_series(), cfg.obs_len, cfg.enc_hidden, cfg.dec_hidden);
        let enc = vb.pp("enc");
        let dec = vb.pp("dec");
        let input_attn = if cfg.input_attention {
            let a = enc.pp("attn");
            Some(InputAttention {
                w_e: linear(2 * m, t, true, a.pp("w_e"))?,
                u_e: linear(t, t, false, a.pp("u_e"))?,
                v_e: linear(t, 1, true, a.pp("v_e"))?,
            })
        } else {
            None
        };
        let a = dec.pp("attn");
        Ok(Self {
            cfg: cfg.clone(),
            input_attn,
            enc_lstm: Lstm::new(n, m, enc.pp("lstm"))?,
            temp_attn: TemporalAttention {
                w_d: linear(2 * p, m, true, a.pp("w_d"))?,
                u_d: linear(m, m, false, a.pp("u_d"))?,
                v_d: linear(m, 1, true, a.pp("v_d"))?,
            },
            dec_lstm: Lstm::new(2, p, dec.pp("lstm"))?,
            input: linear(2 + m, 2, true, dec.pp("input"))?,
            head_w: linear(p + m, p, true, dec.pp("head").pp("w"))?,
            head_v: linear(p, 2, true, dec.pp("head").pp("v"))?,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DarnnConfig {
        &self.cfg
    }

    /// Forward over a batch, rolling the decoder out for `horizon` steps (≥ 1).
    pub fn forward(&self, batch: &DarnnBatch, horizon: usize) -> Result<DarnnOutput> {
        let cfg = &self.cfg;
        let (b, n, t) = batch.x.dims3()?;
        if n != cfg.n_series() || t != cfg.obs_len || horizon == 0 {
            return Err(Error::Input(format!(
                "batch has N {n}, T {t}, horizon {horizon}; model has N {}, T {}",
                cfg.n_series(),
                cfg.obs_len
            )));
        }
        let (m, p) = (cfg.enc_hidden, cfg.dec_hidden);
        let dev = batch.x.device();
        // The prior of each step, (B, 2), added to the head's output.
        let prior_at = |k: usize| -> Result<Option<Tensor>> {
            match &batch.prior {
                Some(pr) if k < pr.dim(1)? => Ok(Some(pr.narrow(1, k, 1)?.squeeze(1)?)),
                Some(_) => Err(Error::Input(format!(
                    "horizon {horizon} is longer than the prior's {} steps",
                    cfg.pred_len
                ))),
                None => Ok(None),
            }
        };

        // ---- Encoder with input attention.
        let enc = self.enc_lstm.cell()?;
        // h, s: (m, B), feature-major.
        let mut h = Tensor::zeros((m, b), batch.x.dtype(), dev)?;
        let mut s = h.clone();
        // U_e x^k for every series: (B, N, T) -> (B, N, T).
        let attn_pre = match &self.input_attn {
            Some(a) => Some(a.u_e.forward(&batch.x)?),
            None => None,
        };
        // Masked scores: e·mask + (1e9·mask − 1e9): exactly e for members, −1e9 for padding.
        let mask_shift = batch.mask.affine(-MASKED_SCORE, MASKED_SCORE)?;
        let mut input_attention = Vec::new();
        let mut enc_states = Vec::with_capacity(t);
        for step in 0..t {
            // x_t: (B, N)
            let x_t = batch.x.narrow(2, step, 1)?.squeeze(2)?;
            let x_in = match (&self.input_attn, &attn_pre) {
                (Some(a), Some(ux)) => {
                    // [h; s]: (2m, B) -> (B, 2m) -> W_e -> (B, T) -> (B, 1, T)
                    let hs = Tensor::cat(&[&h, &s], 0)?.t()?;
                    let we = a.w_e.forward(&hs)?.unsqueeze(1)?;
                    // (B, N, T) + (B, 1, T) -> tanh -> v_e -> (B, N, 1) -> (B, N)
                    let mut e = a.v_e.forward(&ux.broadcast_add(&we)?.tanh()?)?.squeeze(2)?;
                    if cfg.alpha_scaling {
                        // alpha^k(t): (B, N)
                        e = (e * batch.alpha.narrow(2, step, 1)?.squeeze(2)?)?;
                    }
                    let e = ((e * &batch.mask)? + &mask_shift)?;
                    // a_t: softmax over the N series, (B, N)
                    let a_t = candle_nn::ops::softmax(&e, D::Minus1)?;
                    let x_in = (&a_t * &x_t)?;
                    input_attention.push(a_t);
                    x_in
                }
                _ => x_t,
            };
            // (B, N) -> gates (4m, B) -> (h, s) (m, B)
            let gates = enc.input_gates(&x_in)?;
            (h, s) = enc.step(&gates, &h, &s)?;
            enc_states.push(h.clone());
        }
        // Encoder states H: T × (m, B) -> (T, m, B) -> (B, T, m)
        let hmat = Tensor::stack(&enc_states, 0)?
            .permute((2, 0, 1))?
            .contiguous()?;
        // U_d h_i: (B, T, m)
        let ud_h = self.temp_attn.u_d.forward(&hmat)?;

        // ---- Decoder with temporal attention.
        let dec = self.dec_lstm.cell()?;
        let mut d = Tensor::zeros((p, b), batch.x.dtype(), dev)?;
        let mut ds = d.clone();
        let mut temporal_attention = Vec::with_capacity(t - 1 + horizon);
        let mut attend = |d: &Tensor, ds: &Tensor| -> Result<Tensor> {
            // [d; s]: (2p, B) -> (B, 2p) -> W_d -> (B, m) -> (B, 1, m)
            let q = self
                .temp_attn
                .w_d
                .forward(&Tensor::cat(&[d, ds], 0)?.t()?)?
                .unsqueeze(1)?;
            // (B, T, m) + (B, 1, m) -> tanh -> v_d -> (B, T, 1) -> (B, T)
            let l = self
                .temp_attn
                .v_d
                .forward(&ud_h.broadcast_add(&q)?.tanh()?)?
                .squeeze(2)?;
            let beta = candle_nn::ops::softmax(&l, D::Minus1)?;
            // (B, 1, T) @ (B, T, m) -> (B, 1, m) -> (B, m)
            let ctx = beta.unsqueeze(1)?.matmul(&hmat)?.squeeze(1)?;
            temporal_attention.push(beta);
            Ok(ctx)
        };
        for step in 0..t - 1 {
            let ctx = attend(&d, &ds)?;
            // y_t: (B, 2); Input([y_t; ctx]): (B, 2 + m) -> (B, 2)
            let y_t = batch.y_hist.narrow(1, step, 1)?.squeeze(1)?;
            let inp = self.input.forward(&Tensor::cat(&[&y_t, &ctx], 1)?)?;
            (d, ds) = dec.step(&dec.input_gates(&inp)?, &d, &ds)?;
        }
        let mut ctx = attend(&d, &ds)?;
        // Head([d; ctx]): (B, p + m) -> (B, p) -> (B, 2)
        // (+ prior_k: (B, 2) when the encoding has one)
        let head = |d: &Tensor, ctx: &Tensor, k: usize| -> Result<Tensor> {
            let z = self.head_w.forward(&Tensor::cat(&[&d.t()?, ctx], 1)?)?;
            let out = self.head_v.forward(&z)?;
            Ok(match prior_at(k)? {
                Some(pr) => (pr + out)?,
                None => out,
            })
        };
        let mut yhat = head(&d, &ctx, 0)?;
        let mut outputs = vec![yhat.clone()];
        for k in 1..horizon {
            let inp = self.input.forward(&Tensor::cat(&[&yhat, &ctx], 1)?)?;
            (d, ds) = dec.step(&dec.input_gates(&inp)?, &d, &ds)?;
            ctx = attend(&d, &ds)?;
            yhat = head(&d, &ctx, k)?;
            outputs.push(yhat.clone());
        }
        // H × (B, 2) -> (B, H, 2)
        let pred = Tensor::stack(&outputs, 1)?;
        Ok(DarnnOutput {
            pred,
            input_attention,
            temporal_attention,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::DType;
    use candle_nn::VarMap;
    use neurosym_core::rng::Rng;

    fn tiny(alpha: bool, input_attention: bool) -> DarnnConfig {
        DarnnConfig {
            n_star: 4,
            obs_len: 3,
            pred_len: 4,
            enc_hidden: 8,
            dec_hidden: 6,
            input_attention,
            alpha_scaling: alpha,
            radius: 3.7,
            static_objects: vec![],
            encoding: super::super::Encoding::Absolute,
        }
    }

    fn batch(cfg: &DarnnConfig, b: usize, real: usize, rng: &mut Rng) -> Result<DarnnBatch> {
        let (n, t) = (cfg.n_series(), cfg.obs_len);
        let mut x = vec![0f32; b * n * t];
        let mut alpha = vec![0f32; b * n * t];
        let mut mask = vec![0f32; b * n];
        for bi in 0..b {
            for k in 0..n {
                let member = k % cfg.n_star;
                let is_real = member < real;
                mask[bi * n + k] = if is_real { 1.0 } else { 0.0 };
                for i in 0..t {
                    let at = (bi * n + k) * t + i;
                    // Padded series are 0 in the data; give them values here so that a leak of
                    // attention to them would show in the output.
                    x[at] = rng.uniform(-3.0, 3.0) as f32;
                    alpha[at] = if member == 0 {
                        1.0
                    } else {
                        rng.uniform(0.0, 0.2) as f32
                    };
                }
            }
        }
        let mut y = vec![0f32; b * (t - 1) * 2];
        rng.fill_normal_f32(&mut y);
        let dev = Device::Cpu;
        Ok(DarnnBatch {
            x: Tensor::from_vec(x, (b, n, t), &dev)?,
            alpha: Tensor::from_vec(alpha, (b, n, t), &dev)?,
            mask: Tensor::from_vec(mask, (b, n), &dev)?,
            y_hist: Tensor::from_vec(y, (b, t - 1, 2), &dev)?,
            target: None,
            prior: None,
        })
    }

    fn model(cfg: &DarnnConfig, seed: u64) -> Result<(Darnn, VarMap)> {
        let vm = VarMap::new();
        let net = Darnn::new(cfg, VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu))?;
        super::super::init::tf_init(&vm, &mut Rng::new(seed))?;
        Ok((net, vm))
    }

    #[test]
    fn shapes_and_masked_series_get_exactly_zero_attention() -> Result<()> {
        for alpha in [false, true] {
            let cfg = tiny(alpha, true);
            let (net, _) = model(&cfg, 1)?;
            let mut rng = Rng::new(2);
            let b = batch(&cfg, 3, 2, &mut rng)?;
            let out = net.forward(&b, 5)?;
            assert_eq!(out.pred.dims(), &[3, 5, 2]);
            assert_eq!(out.input_attention.len(), cfg.obs_len);
            assert_eq!(out.temporal_attention.len(), cfg.obs_len - 1 + 5);
            for a in &out.input_attention {
                assert_eq!(a.dims(), &[3, cfg.n_series()]);
                let rows: Vec<Vec<f32>> = a.to_vec2()?;
                for row in rows {
                    for (k, v) in row.iter().enumerate() {
                        if k % cfg.n_star >= 2 {
                            assert_eq!(*v, 0.0, "masked series {k} got attention {v}");
                        } else {
                            assert!(*v > 0.0);
                        }
                    }
                    assert!((row.iter().sum::<f32>() - 1.0).abs() < 1e-5);
                }
            }
            for beta in &out.temporal_attention {
                assert_eq!(beta.dims(), &[3, cfg.obs_len]);
            }
            // Changing a padded series' values changes nothing.
            let mut b2 = b.clone();
            let pad_noise = (Tensor::ones_like(&b.x)? * 7.0)?
                .broadcast_mul(&b.mask.affine(-1.0, 1.0)?.unsqueeze(2)?)?;
            b2.x = (&b.x + pad_noise)?;
            // The padded series also feed the LSTM through a_t ⊙ x_t = 0 · x: unchanged output.
            let o2 = net.forward(&b2, 5)?;
            let diff = (&out.pred - &o2.pred)?
                .abs()?
                .max_all()?
                .to_scalar::<f32>()?;
            assert_eq!(diff, 0.0);
        }
        Ok(())
    }

    #[test]
    fn alpha_scales_the_scores_and_is_ignored_without_scaling() -> Result<()> {
        let mut rng = Rng::new(3);
        for alpha in [false, true] {
            let cfg = tiny(alpha, true);
            let (net, _) = model(&cfg, 4)?;
            let b = batch(&cfg, 2, 3, &mut rng)?;
            let mut b2 = b.clone();
            b2.alpha = (&b.alpha * 0.0)?;
            let (o1, o2) = (net.forward(&b, 2)?, net.forward(&b2, 2)?);
            let diff = (&o1.pred - &o2.pred)?
                .abs()?
                .max_all()?
                .to_scalar::<f32>()?;
            if alpha {
                assert!(diff > 0.0, "alpha had no effect");
                // alpha 0 everywhere: every real series scores 0 -> uniform attention over members.
                let a: Vec<Vec<f32>> = o2.input_attention[0].to_vec2()?;
                let expected = 1.0 / (3 * 2) as f32;
                for row in a {
                    for (k, v) in row.iter().enumerate() {
                        let want = if k % cfg.n_star < 3 { expected } else { 0.0 };
                        assert!((v - want).abs() < 1e-6, "{v} vs {want}");
                    }
                }
            } else {
                assert_eq!(diff, 0.0);
            }
        }
        Ok(())
    }

    #[test]
    fn no_input_attention_has_no_attention_weights_and_refuses_alpha() -> Result<()> {
        let cfg = tiny(false, false);
        let (net, vm) = model(&cfg, 5)?;
        let out = net.forward(&batch(&cfg, 2, 4, &mut Rng::new(6))?, 3)?;
        assert!(out.input_attention.is_empty());
        assert_eq!(out.pred.dims(), &[2, 3, 2]);
        let data = vm.data().lock().map_err(|_| Error::Config("lock".into()))?;
        assert!(data.keys().all(|k| !k.starts_with("enc.attn")));
        assert!(tiny(true, false).validate().is_err());
        Ok(())
    }

    #[test]
    fn gradients_reach_both_groups() -> Result<()> {
        let cfg = tiny(true, true);
        let (net, vm) = model(&cfg, 7)?;
        let out = net.forward(&batch(&cfg, 2, 3, &mut Rng::new(8))?, 4)?;
        let grads = out.pred.sqr()?.mean_all()?.backward()?;
        let data = vm.data().lock().map_err(|_| Error::Config("lock".into()))?;
        for name in [
            "enc.attn.w_e.weight",
            "enc.lstm.weight_ih_l0",
            "dec.attn.u_d.weight",
            "dec.head.v.bias",
        ] {
            let g = grads
                .get(data[name].as_tensor())
                .ok_or_else(|| Error::Config(name.into()))?;
            assert!(g.abs()?.sum_all()?.to_scalar::<f32>()? > 0.0, "{name}");
        }
        Ok(())
    }
}
