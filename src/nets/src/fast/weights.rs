//! The fast path's weights: taken from the same tensors (PyTorch names) the candle generator loads,
//! checked against the configuration, and rearranged once at load time into the layouts the kernels
//! read (transposed, so the inner loops run over output columns) with the linear layers that feed
//! each other folded into one (exact algebra, computed in f64):
//!
//! - encoder input: `W_ih (W_se d + b_se) + b_ih + b_hh = A_e d + a_e`, `A_e = W_ih W_se` (4h × 2);
//! - decoder feedback: the input of step t + 1 is `W_ih (W_se (W_pos h_t + b_pos) + b_se) + b`, so
//!   step t + 1's gates are `(W_hh + W_ih W_se W_pos) h_t + b'`: one `(4h × h)` product per step;
//! - decoder step 0: `h0 = [ctx ; z]`, so `W_hh h0 = W_hh,ctx ctx + W_hh,z z`: the context part is
//!   computed once per agent, the noise part once per sample, and added per row;
//! - pooling: the factorised first layers of `sgan::pool` and `sgan::neurosym_pool`.

use std::collections::HashMap;

use candle_core::{DType, Tensor};

use crate::model_file::ModelFileError;
use crate::sgan::config::{Decoding, NoiseDraws};
use crate::sgan::{Pooling, SganConfig};

/// SGAN `PoolHiddenNet`, factorised: `pre_ij = relu(u_j − v_i)` with `v = p Mᵀ`,
/// `u = H W1_hᵀ + v + c`.
#[derive(Debug, Clone)]
pub(super) struct PoolNetWeights {
    /// `Mᵀ = (W1_e A)ᵀ`, (2, hid).
    pub mt: Vec<f32>,
    /// `c = W1_e a + b1`, (hid).
    pub c: Vec<f32>,
    /// `W1_hᵀ`, (h, hid).
    pub w1h_t: Vec<f32>,
    /// `W2ᵀ`, (hid, bottleneck).
    pub w2_t: Vec<f32>,
    /// `b2`, (bottleneck).
    pub b2: Vec<f32>,
}

/// NeuroSyM pooling, factorised: `pre_r = [w⊙d ; w] Vᵀ + (H W1_hᵀ)_j + b1`.
#[derive(Debug, Clone)]
pub(super) struct NeuroSymWeights {
    /// `Vᵀ`, (3T, hid): rows `t·2 + xy` hold `M_t = W1_e,t A`, rows `2T + t` hold `c_t = W1_e,t a`.
    pub vt: Vec<f32>,
    /// `W1_hᵀ`, (h, hid).
    pub w1h_t: Vec<f32>,
    /// `b1`, (hid).
    pub b1: Vec<f32>,
    /// `Σ_{t ≥ 1} c_t`, (hid): the weight rows' part of a pair whose weight is the same at every
    /// step after the first (`fast::neurosym_pool`).
    pub c_sum: Vec<f32>,
    /// `W2ᵀ`, (hid, bottleneck).
    pub w2_t: Vec<f32>,
    /// `b2`, (bottleneck).
    pub b2: Vec<f32>,
}

/// The generator's pooling.
#[derive(Debug, Clone)]
pub(super) enum PoolWeights {
    /// No pooling (SGAN-20V-20).
    None,
    /// SGAN pooling.
    PoolNet(PoolNetWeights),
    /// NeuroSyM pooling.
    NeuroSym(NeuroSymWeights),
}

/// All weights of the fast generator.
#[derive(Debug, Clone)]
pub(super) struct FastWeights {
    /// Observed steps T.
    pub obs_len: usize,
    /// Decoder steps.
    pub pred_len: usize,
    /// Encoder hidden size.
    pub h_enc: usize,
    /// Decoder hidden size.
    pub h_dec: usize,
    /// `mlp_decoder_context` hidden width.
    pub mlp_dim: usize,
    /// Context width (h_dec − noise_dim).
    pub ctx_dim: usize,
    /// Noise size.
    pub noise_dim: usize,
    /// Standard deviation of the noise when sampling (`SganConfig::noise_std`).
    pub noise_std: f32,
    /// How the noise is drawn when sampling (`SganConfig::noise_draws`).
    pub noise_draws: NoiseDraws,
    /// Pooling output width (0 without pooling).
    pub bottleneck: usize,
    /// Pooling hidden width (`pool_mlp_dim`).
    pub pool_hid: usize,
    /// Encoder `A_eᵀ`, (2, 4h): row 0 multiplies x, row 1 y.
    pub enc_a_t: Vec<f32>,
    /// Encoder `a_e`, (4h).
    pub enc_bias: Vec<f32>,
    /// Encoder `W_hhᵀ`, (h, 4h).
    pub enc_whh_t: Vec<f32>,
    /// The pooling.
    pub pool: PoolWeights,
    /// `mlp_decoder_context.0` transposed, (h_enc + bottleneck, mlp), and its bias.
    pub ctx_w1_t: Vec<f32>,
    /// Bias of `mlp_decoder_context.0`.
    pub ctx_b1: Vec<f32>,
    /// `mlp_decoder_context.2` transposed, (mlp, ctx), and its bias.
    pub ctx_w2_t: Vec<f32>,
    /// Bias of `mlp_decoder_context.2`.
    pub ctx_b2: Vec<f32>,
    /// Decoder `W_hh,ctxᵀ`, (ctx, 4h).
    pub dec_whh_ctx_t: Vec<f32>,
    /// Decoder `W_hh,zᵀ`, (noise, 4h).
    pub dec_whh_z_t: Vec<f32>,
    /// Decoder step-0 input `A_0ᵀ = (W_ih W_se)ᵀ`, (2, 4h).
    pub dec_a0_t: Vec<f32>,
    /// Decoder step-0 input bias `W_ih b_se + b_ih + b_hh`, (4h).
    pub dec_a0_bias: Vec<f32>,
    /// Decoder feedback `(W_hh + W_ih W_se W_pos)ᵀ`, (h, 4h).
    pub dec_fold_t: Vec<f32>,
    /// Decoder feedback bias `W_ih (W_se b_pos + b_se) + b_ih + b_hh`, (4h).
    pub dec_fold_bias: Vec<f32>,
    /// `hidden2pos.weight`, (2, h).
    pub w_pos: Vec<f32>,
    /// `hidden2pos.bias`, (2).
    pub b_pos: Vec<f32>,
    /// What `hidden2pos` gives (see [`crate::sgan::config::Decoding`]).
    pub decoding: Decoding,
    /// Speed-gated noise (`SganConfig::noise_gate_speed`, 0 = off).
    pub noise_gate_speed: f32,
}

/// A row-major f64 matrix, for the load-time products.
#[derive(Debug, Clone)]
struct Mat {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl Mat {
    fn at(&self, r: usize, c: usize) -> f64 {
        self.data[r * self.cols + c]
    }

    fn matmul(&self, o: &Mat) -> Mat {
        let mut data = vec![0f64; self.rows * o.cols];
        for r in 0..self.rows {
            for k in 0..self.cols {
                let a = self.at(r, k);
                for c in 0..o.cols {
                    data[r * o.cols + c] += a * o.at(k, c);
                }
            }
        }
        Mat {
            rows: self.rows,
            cols: o.cols,
            data,
        }
    }

    /// Columns `c0 .. c0 + w`.
    fn cols(&self, c0: usize, w: usize) -> Mat {
        let mut data = Vec::with_capacity(self.rows * w);
        for r in 0..self.rows {
            data.extend_from_slice(&self.data[r * self.cols + c0..r * self.cols + c0 + w]);
        }
        Mat {
            rows: self.rows,
            cols: w,
            data,
        }
    }

    fn column(v: &[f64]) -> Mat {
        Mat {
            rows: v.len(),
            cols: 1,
            data: v.to_vec(),
        }
    }

    fn f32(&self) -> Vec<f32> {
        self.data.iter().map(|&v| v as f32).collect()
    }

    fn t_f32(&self) -> Vec<f32> {
        let mut out = Vec::with_capacity(self.data.len());
        for c in 0..self.cols {
            for r in 0..self.rows {
                out.push(self.at(r, c) as f32);
            }
        }
        out
    }
}

fn add(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + y).collect()
}

fn to_f32(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}

/// Reads the named tensors with shape checks.
struct Source<'a> {
    tensors: &'a HashMap<String, Tensor>,
}

impl Source<'_> {
    fn get(&self, name: &str, dims: &[usize]) -> Result<Mat, ModelFileError> {
        let t = self
            .tensors
            .get(name)
            .ok_or_else(|| ModelFileError::Incompatible(format!("missing tensor {name}")))?;
        if t.dims() != dims {
            return Err(ModelFileError::Incompatible(format!(
                "tensor {name} has shape {:?}, the configuration needs {dims:?}",
                t.dims()
            )));
        }
        let bad =
            |e: candle_core::Error| ModelFileError::Incompatible(format!("tensor {name}: {e}"));
        let data: Vec<f64> = t
            .to_dtype(DType::F64)
            .and_then(|t| t.flatten_all())
            .and_then(|t| t.to_vec1::<f64>())
            .map_err(bad)?;
        if data.iter().any(|v| !v.is_finite()) {
            return Err(ModelFileError::Incompatible(format!(
                "tensor {name} has non-finite values"
            )));
        }
        let (rows, cols) = match dims {
            [r, c] => (*r, *c),
            [n] => (*n, 1),
            _ => (data.len(), 1),
        };
        Ok(Mat { rows, cols, data })
    }

    fn vec(&self, name: &str, len: usize) -> Result<Vec<f64>, ModelFileError> {
        Ok(self.get(name, &[len])?.data)
    }
}

impl FastWeights {
    /// Builds the fast weights from generator tensors named as in PyTorch (see `sgan::generator`).
    ///
    /// Fails with [`ModelFileError::Incompatible`] for a missing tensor, a shape that does not fit
    /// `cfg`, or a non-finite value.
    pub fn from_tensors(
        cfg: &SganConfig,
        tensors: &HashMap<String, Tensor>,
    ) -> Result<Self, ModelFileError> {
        cfg.validate()
            .map_err(|e| ModelFileError::Incompatible(e.to_string()))?;
        let src = Source { tensors };
        let (emb, he, hd) = (cfg.embedding_dim, cfg.encoder_h_dim_g, cfg.decoder_h_dim_g);
        let t_len = cfg.obs_len;

        // Encoder.
        let e_wih = src.get("encoder.encoder.weight_ih_l0", &[4 * he, emb])?;
        let e_whh = src.get("encoder.encoder.weight_hh_l0", &[4 * he, he])?;
        let e_b = add(
            &src.vec("encoder.encoder.bias_ih_l0", 4 * he)?,
            &src.vec("encoder.encoder.bias_hh_l0", 4 * he)?,
        );
        let e_wse = src.get("encoder.spatial_embedding.weight", &[emb, 2])?;
        let e_bse = src.vec("encoder.spatial_embedding.bias", emb)?;
        let enc_a = e_wih.matmul(&e_wse);
        let enc_bias = add(&e_wih.matmul(&Mat::column(&e_bse)).data, &e_b);

        // Pooling.
        let hid = cfg.pool_mlp_dim;
        let bott = cfg.bottleneck_dim;
        let pool = match cfg.pooling {
            Pooling::None => PoolWeights::None,
            Pooling::PoolNet => {
                let p = "pool_net";
                let wse = src.get(&format!("{p}.spatial_embedding.weight"), &[emb, 2])?;
                let bse = src.vec(&format!("{p}.spatial_embedding.bias"), emb)?;
                let w1 = src.get(&format!("{p}.mlp_pre_pool.0.weight"), &[hid, emb + he])?;
                let b1 = src.vec(&format!("{p}.mlp_pre_pool.0.bias"), hid)?;
                let w2 = src.get(&format!("{p}.mlp_pre_pool.2.weight"), &[bott, hid])?;
                let b2 = src.vec(&format!("{p}.mlp_pre_pool.2.bias"), bott)?;
                let w1_e = w1.cols(0, emb);
                let m = w1_e.matmul(&wse);
                let c = add(&w1_e.matmul(&Mat::column(&bse)).data, &b1);
                PoolWeights::PoolNet(PoolNetWeights {
                    mt: m.t_f32(),
                    c: to_f32(&c),
                    w1h_t: w1.cols(emb, he).t_f32(),
                    w2_t: w2.t_f32(),
                    b2: to_f32(&b2),
                })
            }
            Pooling::NeuroSym => {
                let p = "pool_net_g";
                let wse = src.get(&format!("{p}.spatial_embedding.weight"), &[emb, 2])?;
                let bse = src.vec(&format!("{p}.spatial_embedding.bias"), emb)?;
                let w1 = src.get(
                    &format!("{p}.mlp_pre_pool.0.weight"),
                    &[hid, t_len * emb + he],
                )?;
                let b1 = src.vec(&format!("{p}.mlp_pre_pool.0.bias"), hid)?;
                let w2 = src.get(&format!("{p}.mlp_pre_pool.2.weight"), &[bott, hid])?;
                let b2 = src.vec(&format!("{p}.mlp_pre_pool.2.bias"), bott)?;
                // Vᵀ (3T, hid) and Σ_{t ≥ 1} c_t
                let mut vt = vec![0f32; 3 * t_len * hid];
                let mut c_sum = vec![0f64; hid];
                for t in 0..t_len {
                    let w1_t = w1.cols(t * emb, emb);
                    let m_t = w1_t.matmul(&wse); // (hid, 2)
                    let c_t = w1_t.matmul(&Mat::column(&bse)); // (hid, 1)
                    for h in 0..hid {
                        vt[(t * 2) * hid + h] = m_t.at(h, 0) as f32;
                        vt[(t * 2 + 1) * hid + h] = m_t.at(h, 1) as f32;
                        vt[(2 * t_len + t) * hid + h] = c_t.at(h, 0) as f32;
                        if t > 0 {
                            c_sum[h] += c_t.at(h, 0);
                        }
                    }
                }
                PoolWeights::NeuroSym(NeuroSymWeights {
                    vt,
                    w1h_t: w1.cols(t_len * emb, he).t_f32(),
                    b1: to_f32(&b1),
                    c_sum: to_f32(&c_sum),
                    w2_t: w2.t_f32(),
                    b2: to_f32(&b2),
                })
            }
        };

        // mlp_decoder_context.
        let (ctx_in, mlp, ctx) = (cfg.context_in_dim(), cfg.mlp_dim, cfg.context_out_dim());
        let c_w1 = src.get("mlp_decoder_context.0.weight", &[mlp, ctx_in])?;
        let c_b1 = src.vec("mlp_decoder_context.0.bias", mlp)?;
        let c_w2 = src.get("mlp_decoder_context.2.weight", &[ctx, mlp])?;
        let c_b2 = src.vec("mlp_decoder_context.2.bias", ctx)?;

        // Decoder.
        let d_wih = src.get("decoder.decoder.weight_ih_l0", &[4 * hd, emb])?;
        let d_whh = src.get("decoder.decoder.weight_hh_l0", &[4 * hd, hd])?;
        let d_b = add(
            &src.vec("decoder.decoder.bias_ih_l0", 4 * hd)?,
            &src.vec("decoder.decoder.bias_hh_l0", 4 * hd)?,
        );
        let d_wse = src.get("decoder.spatial_embedding.weight", &[emb, 2])?;
        let d_bse = src.vec("decoder.spatial_embedding.bias", emb)?;
        let w_pos = src.get("decoder.hidden2pos.weight", &[2, hd])?;
        let b_pos = src.vec("decoder.hidden2pos.bias", 2)?;
        let a0 = d_wih.matmul(&d_wse); // (4h, 2)
        let a0_bias = add(&d_wih.matmul(&Mat::column(&d_bse)).data, &d_b);
        let fold = {
            let extra = a0.matmul(&w_pos); // (4h, h)
            Mat {
                rows: 4 * hd,
                cols: hd,
                data: add(&d_whh.data, &extra.data),
            }
        };
        let fold_bias = add(&a0.matmul(&Mat::column(&b_pos)).data, &a0_bias);
        let bottleneck = match cfg.pooling {
            Pooling::None => 0,
            _ => bott,
        };
        Ok(Self {
            obs_len: t_len,
            pred_len: cfg.pred_len,
            h_enc: he,
            h_dec: hd,
            mlp_dim: mlp,
            ctx_dim: ctx,
            noise_dim: cfg.noise_dim,
            noise_std: cfg.noise_std,
            noise_draws: cfg.noise_draws,
            bottleneck,
            pool_hid: hid,
            enc_a_t: enc_a.t_f32(),
            enc_bias: to_f32(&enc_bias),
            enc_whh_t: e_whh.t_f32(),
            pool,
            ctx_w1_t: c_w1.t_f32(),
            ctx_b1: to_f32(&c_b1),
            ctx_w2_t: c_w2.t_f32(),
            ctx_b2: to_f32(&c_b2),
            dec_whh_ctx_t: d_whh.cols(0, ctx).t_f32(),
            dec_whh_z_t: d_whh.cols(ctx, cfg.noise_dim).t_f32(),
            dec_a0_t: a0.t_f32(),
            dec_a0_bias: to_f32(&a0_bias),
            dec_fold_t: fold.t_f32(),
            dec_fold_bias: to_f32(&fold_bias),
            w_pos: w_pos.f32(),
            b_pos: to_f32(&b_pos),
            decoding: cfg.decoding,
            noise_gate_speed: cfg.noise_gate_speed,
        })
    }
}
