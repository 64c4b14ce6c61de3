//! The generator's parameters as flat f32 buffers under their PyTorch names, unfolded (as the
//! candle generator holds them), and the same layout for their gradients.

use std::collections::HashMap;

use candle_core::{DType, Tensor};

use crate::sgan::{Pooling, SganConfig};
use crate::{Error, Result};

/// A linear layer `y = x Wᵀ + b`: `w` `(out, inp)` row-major, `b` `(out)`.
#[derive(Debug, Clone)]
pub(super) struct Linear {
    pub name: String,
    pub out: usize,
    pub inp: usize,
    pub w: Vec<f32>,
    pub b: Vec<f32>,
    /// `Wᵀ` `(inp, out)`, the forward's layout (not a parameter; empty in gradients).
    pub wt: Vec<f32>,
}

/// A one-layer LSTM (gates i, f, g, o): `w_ih` `(4h, inp)`, `w_hh` `(4h, h)`.
#[derive(Debug, Clone)]
pub(super) struct Lstm {
    pub name: String,
    pub h: usize,
    pub inp: usize,
    pub w_ih: Vec<f32>,
    pub w_hh: Vec<f32>,
    pub b_ih: Vec<f32>,
    pub b_hh: Vec<f32>,
    /// `W_ihᵀ` `(inp, 4h)` and `W_hhᵀ` `(h, 4h)` (not parameters; empty in gradients).
    pub w_ih_t: Vec<f32>,
    pub w_hh_t: Vec<f32>,
    /// `b_ih + b_hh` (not a parameter; empty in gradients).
    pub bias: Vec<f32>,
}

/// A pooling layer: `spatial_embedding` (2 → emb), `mlp_pre_pool` `[steps·emb + h → hid → bott]`.
/// SGAN pooling is the one-step case (`steps` = 1, the last observed positions, weight 1).
#[derive(Debug, Clone)]
pub(super) struct Pool {
    /// Observed steps whose relative positions the first layer reads (1 or obs_len).
    pub steps: usize,
    pub emb: Linear,
    pub l1: Linear,
    pub l2: Linear,
}

/// Every parameter of the generator.
#[derive(Debug, Clone)]
pub(super) struct Params {
    pub enc_emb: Linear,
    pub enc: Lstm,
    pub pool: Option<Pool>,
    pub ctx1: Linear,
    pub ctx2: Linear,
    pub dec_emb: Linear,
    pub dec: Lstm,
    pub pos: Linear,
}

/// Reads `name` from `tensors` as f32 with shape `dims`.
fn read(tensors: &HashMap<String, Tensor>, name: &str, dims: &[usize]) -> Result<Vec<f32>> {
    let t = tensors
        .get(name)
        .ok_or_else(|| Error::Config(format!("missing generator tensor {name}")))?;
    if t.dims() != dims {
        return Err(Error::Config(format!(
            "generator tensor {name} has shape {:?}, expected {dims:?}",
            t.dims()
        )));
    }
    Ok(t.to_dtype(DType::F32)?.flatten_all()?.to_vec1::<f32>()?)
}

/// `(rows, cols)` row-major to `(cols, rows)`.
fn transpose(m: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    let mut out = vec![0f32; m.len()];
    for r in 0..rows {
        for c in 0..cols {
            out[c * rows + r] = m[r * cols + c];
        }
    }
    out
}

impl Linear {
    fn load(t: &HashMap<String, Tensor>, name: &str, inp: usize, out: usize) -> Result<Self> {
        let w = read(t, &format!("{name}.weight"), &[out, inp])?;
        let b = read(t, &format!("{name}.bias"), &[out])?;
        Ok(Self {
            name: name.to_string(),
            out,
            inp,
            wt: transpose(&w, out, inp),
            w,
            b,
        })
    }

    fn zeros(&self) -> Self {
        Self {
            name: self.name.clone(),
            out: self.out,
            inp: self.inp,
            w: vec![0.0; self.w.len()],
            b: vec![0.0; self.b.len()],
            wt: Vec::new(),
        }
    }

    fn visit<'a>(&'a self, f: &mut impl FnMut(String, Vec<usize>, &'a [f32])) {
        f(
            format!("{}.weight", self.name),
            vec![self.out, self.inp],
            &self.w,
        );
        f(format!("{}.bias", self.name), vec![self.out], &self.b);
    }

    fn visit_mut(&mut self, f: &mut impl FnMut(&mut [f32])) {
        f(&mut self.w);
        f(&mut self.b);
    }
}

impl Lstm {
    fn load(t: &HashMap<String, Tensor>, name: &str, inp: usize, h: usize) -> Result<Self> {
        let g4 = 4 * h;
        let w_ih = read(t, &format!("{name}.weight_ih_l0"), &[g4, inp])?;
        let w_hh = read(t, &format!("{name}.weight_hh_l0"), &[g4, h])?;
        let b_ih = read(t, &format!("{name}.bias_ih_l0"), &[g4])?;
        let b_hh = read(t, &format!("{name}.bias_hh_l0"), &[g4])?;
        Ok(Self {
            name: name.to_string(),
            h,
            inp,
            w_ih_t: transpose(&w_ih, g4, inp),
            w_hh_t: transpose(&w_hh, g4, h),
            bias: b_ih.iter().zip(&b_hh).map(|(a, b)| a + b).collect(),
            w_ih,
            w_hh,
            b_ih,
            b_hh,
        })
    }

    fn zeros(&self) -> Self {
        Self {
            name: self.name.clone(),
            h: self.h,
            inp: self.inp,
            w_ih: vec![0.0; self.w_ih.len()],
            w_hh: vec![0.0; self.w_hh.len()],
            b_ih: vec![0.0; self.b_ih.len()],
            b_hh: vec![0.0; self.b_hh.len()],
            w_ih_t: Vec::new(),
            w_hh_t: Vec::new(),
            bias: Vec::new(),
        }
    }

    fn visit<'a>(&'a self, f: &mut impl FnMut(String, Vec<usize>, &'a [f32])) {
        let (g4, n) = (4 * self.h, &self.name);
        f(format!("{n}.weight_ih_l0"), vec![g4, self.inp], &self.w_ih);
        f(format!("{n}.weight_hh_l0"), vec![g4, self.h], &self.w_hh);
        f(format!("{n}.bias_ih_l0"), vec![g4], &self.b_ih);
        f(format!("{n}.bias_hh_l0"), vec![g4], &self.b_hh);
    }

    fn visit_mut(&mut self, f: &mut impl FnMut(&mut [f32])) {
        f(&mut self.w_ih);
        f(&mut self.w_hh);
        f(&mut self.b_ih);
        f(&mut self.b_hh);
    }
}

impl Params {
    /// Reads the generator's tensors (PyTorch names, as `sgan::Generator` creates them).
    pub fn load(cfg: &SganConfig, t: &HashMap<String, Tensor>) -> Result<Self> {
        cfg.validate()?;
        let (emb, he, hd) = (cfg.embedding_dim, cfg.encoder_h_dim_g, cfg.decoder_h_dim_g);
        let (hid, bott) = (cfg.pool_mlp_dim, cfg.bottleneck_dim);
        let pool = |prefix: &str, steps: usize| -> Result<Pool> {
            Ok(Pool {
                steps,
                emb: Linear::load(t, &format!("{prefix}.spatial_embedding"), 2, emb)?,
                l1: Linear::load(
                    t,
                    &format!("{prefix}.mlp_pre_pool.0"),
                    steps * emb + he,
                    hid,
                )?,
                l2: Linear::load(t, &format!("{prefix}.mlp_pre_pool.2"), hid, bott)?,
            })
        };
        let pool = match cfg.pooling {
            Pooling::None => None,
            Pooling::PoolNet => Some(pool("pool_net", 1)?),
            Pooling::NeuroSym => Some(pool("pool_net_g", cfg.obs_len)?),
        };
        let (cin, mlp, cout) = (cfg.context_in_dim(), cfg.mlp_dim, cfg.context_out_dim());
        Ok(Self {
            enc_emb: Linear::load(t, "encoder.spatial_embedding", 2, emb)?,
            enc: Lstm::load(t, "encoder.encoder", emb, he)?,
            pool,
            ctx1: Linear::load(t, "mlp_decoder_context.0", cin, mlp)?,
            ctx2: Linear::load(t, "mlp_decoder_context.2", mlp, cout)?,
            dec_emb: Linear::load(t, "decoder.spatial_embedding", 2, emb)?,
            dec: Lstm::load(t, "decoder.decoder", emb, hd)?,
            pos: Linear::load(t, "decoder.hidden2pos", hd, 2)?,
        })
    }

    /// The same layout filled with zeros (for gradients).
    pub fn zeros(&self) -> Self {
        Self {
            enc_emb: self.enc_emb.zeros(),
            enc: self.enc.zeros(),
            pool: self.pool.as_ref().map(|p| Pool {
                steps: p.steps,
                emb: p.emb.zeros(),
                l1: p.l1.zeros(),
                l2: p.l2.zeros(),
            }),
            ctx1: self.ctx1.zeros(),
            ctx2: self.ctx2.zeros(),
            dec_emb: self.dec_emb.zeros(),
            dec: self.dec.zeros(),
            pos: self.pos.zeros(),
        }
    }

    /// Calls `f(name, dims, values)` for every parameter.
    pub fn visit<'a>(&'a self, mut f: impl FnMut(String, Vec<usize>, &'a [f32])) {
        self.enc_emb.visit(&mut f);
        self.enc.visit(&mut f);
        if let Some(p) = &self.pool {
            p.emb.visit(&mut f);
            p.l1.visit(&mut f);
            p.l2.visit(&mut f);
        }
        self.ctx1.visit(&mut f);
        self.ctx2.visit(&mut f);
        self.dec_emb.visit(&mut f);
        self.dec.visit(&mut f);
        self.pos.visit(&mut f);
    }

    /// Calls `f` on every parameter buffer.
    pub fn visit_mut(&mut self, mut f: impl FnMut(&mut [f32])) {
        self.enc_emb.visit_mut(&mut f);
        self.enc.visit_mut(&mut f);
        if let Some(p) = &mut self.pool {
            p.emb.visit_mut(&mut f);
            p.l1.visit_mut(&mut f);
            p.l2.visit_mut(&mut f);
        }
        self.ctx1.visit_mut(&mut f);
        self.ctx2.visit_mut(&mut f);
        self.dec_emb.visit_mut(&mut f);
        self.dec.visit_mut(&mut f);
        self.pos.visit_mut(&mut f);
    }
}
