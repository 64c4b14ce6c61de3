//! A one-layer LSTM with PyTorch's parameters (names, layout, gate order i, f, g, o, both biases) and a
//! cell that is faster on CPU than `candle_nn::LSTM`'s.
//!
//! Same function as PyTorch's `nn.LSTM` cell:
//!
//! ```text
//! gates = W_ih x + b_ih + W_hh h + b_hh          (4h, m), row blocks i, f, g, o
//! c' = σ(f) ⊙ c + σ(i) ⊙ tanh(g);   h' = σ(o) ⊙ tanh(c')
//! ```
//!
//! Why not `candle_nn::LSTM`: with K = 20 samples in the decoder's batch the cell's elementwise work
//! dominates the generator, and on CPU candle's `tanh` costs about 20 ns per element, its `sigmoid`
//! about 2–3 ns, its strided (chunked) elementwise ops several times more than contiguous ones, and
//! each of the ~15 ops allocates a new tensor. So:
//! - the cell works **feature-major** (`(features, m)`, one column per sequence): the gate chunks are
//!   contiguous row blocks;
//! - the biases are summed once per forward and the input projection is one product over all
//!   columns ([`LstmCell::input_gates_fm`]);
//! - for f32 on CPU the pointwise part (`gates, c -> h', c'`) is **one fused op** with its own backward,
//!   with σ and tanh from an exp that the compiler can vectorise (Cephes' `expf` polynomial, about
//!   1 ulp; `tanh(x) = 2σ(2x) − 1`). Other dtypes and devices use [`LstmCell::step_reference`], plain
//!   candle ops; a test checks the two agree in values and gradients.
//!
//! Training init: every parameter U(±1/√h), PyTorch's default.

use candle_core::{CpuStorage, CustomOp2, CustomOp3, DType, Layout, Shape, Tensor};
use candle_nn::{Init, VarBuilder};

use crate::Result;
use crate::activation::{sigmoid_f32, tanh_f32};

/// The parameters of a one-layer LSTM: `weight_ih_l0` (4h, in), `weight_hh_l0` (4h, h),
/// `bias_ih_l0` (4h), `bias_hh_l0` (4h).
#[derive(Debug, Clone)]
pub struct Lstm {
    w_ih: Tensor,
    w_hh: Tensor,
    b_ih: Tensor,
    b_hh: Tensor,
    hidden_dim: usize,
}

impl Lstm {
    /// Loads or creates `LSTM(in_dim → hidden_dim)` under `vb` (PyTorch names).
    pub fn new(in_dim: usize, hidden_dim: usize, vb: VarBuilder) -> Result<Self> {
        let bound = 1.0 / (hidden_dim as f64).sqrt();
        let init = Init::Uniform {
            lo: -bound,
            up: bound,
        };
        let g = 4 * hidden_dim;
        Ok(Self {
            w_ih: vb.get_with_hints((g, in_dim), "weight_ih_l0", init)?,
            w_hh: vb.get_with_hints((g, hidden_dim), "weight_hh_l0", init)?,
            b_ih: vb.get_with_hints(g, "bias_ih_l0", init)?,
            b_hh: vb.get_with_hints(g, "bias_hh_l0", init)?,
            hidden_dim,
        })
    }

    /// Hidden size h.
    pub fn hidden_dim(&self) -> usize {
        self.hidden_dim
    }

    /// The cell weights for one forward pass (biases summed).
    ///
    /// Build it once per forward and reuse it for every step; it is part of the autograd graph.
    pub fn cell(&self) -> Result<LstmCell> {
        Ok(LstmCell {
            w_ih: self.w_ih.clone(),
            w_hh: self.w_hh.clone(),
            // (4h,) -> (4h, 1)
            bias: (&self.b_ih + &self.b_hh)?.unsqueeze(1)?,
            hidden_dim: self.hidden_dim,
        })
    }
}

/// Prepared cell weights of an [`Lstm`] (see [`Lstm::cell`]), working feature-major: gates and states
/// are `(features, m)`, one column per sequence.
#[derive(Debug, Clone)]
pub struct LstmCell {
    w_ih: Tensor,
    w_hh: Tensor,
    bias: Tensor,
    hidden_dim: usize,
}

impl LstmCell {
    /// The input part of the gates for row-major inputs, bias included: `(m, in) -> (4h, m)`.
    pub fn input_gates(&self, x: &Tensor) -> Result<Tensor> {
        // (4h, in) @ (in, m) + (4h, 1) -> (4h, m)
        Ok(self.w_ih.matmul(&x.t()?)?.broadcast_add(&self.bias)?)
    }

    /// The input part of the gates for feature-major inputs, bias included: `(in, m) -> (4h, m)`.
    pub fn input_gates_fm(&self, x: &Tensor) -> Result<Tensor> {
        // (4h, in) @ (in, m) + (4h, 1) -> (4h, m)
        Ok(self.w_ih.matmul(x)?.broadcast_add(&self.bias)?)
    }

    /// One step from input gates `(4h, m)` and state `h`, `c` `(h, m)`: returns `(h', c')`, `(h, m)` each.
    ///
    /// f32 on CPU: the fused pointwise op; otherwise [`LstmCell::step_reference`].
    pub fn step(&self, input_gates: &Tensor, h: &Tensor, c: &Tensor) -> Result<(Tensor, Tensor)> {
        if input_gates.dtype() != DType::F32 || !input_gates.device().is_cpu() {
            return self.step_reference(input_gates, h, c);
        }
        let hd = self.hidden_dim;
        // (4h, h) @ (h, m) + (4h, m) -> (4h, m)
        let pre = (self.w_hh.matmul(h)? + input_gates)?.contiguous()?;
        // (4h, m), (h, m) -> (2h, m) = [h' ; c']
        let hc = pre.apply_op2(&c.contiguous()?, LstmPointwise)?;
        Ok((hc.narrow(0, 0, hd)?, hc.narrow(0, hd, hd)?))
    }

    /// One step with plain candle ops (`sigmoid`, `tanh`): the reference for the fused op, and the path
    /// for dtypes other than f32 and devices other than the CPU.
    pub fn step_reference(
        &self,
        input_gates: &Tensor,
        h: &Tensor,
        c: &Tensor,
    ) -> Result<(Tensor, Tensor)> {
        let hd = self.hidden_dim;
        // (4h, h) @ (h, m) + (4h, m) -> (4h, m)
        let pre = (self.w_hh.matmul(h)? + input_gates)?;
        // (4h, m) -> 4 × (h, m)
        let i = candle_nn::ops::sigmoid(&pre.narrow(0, 0, hd)?)?;
        let f = candle_nn::ops::sigmoid(&pre.narrow(0, hd, hd)?)?;
        let g = pre.narrow(0, 2 * hd, hd)?.tanh()?;
        let o = candle_nn::ops::sigmoid(&pre.narrow(0, 3 * hd, hd)?)?;
        // (h, m)
        let c_next = ((f * c)? + (i * g)?)?;
        let h_next = (o * c_next.tanh()?)?;
        Ok((h_next, c_next))
    }

    /// A zero state `(h, m)` of the cell's dtype and device.
    pub fn zero_state(&self, m: usize) -> Result<Tensor> {
        Ok(Tensor::zeros(
            (self.hidden_dim, m),
            self.bias.dtype(),
            self.bias.device(),
        )?)
    }
}

fn f32_slice<'a>(s: &'a CpuStorage, l: &Layout, what: &str) -> candle_core::Result<&'a [f32]> {
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&s.as_slice::<f32>()?[a..b]),
        None => candle_core::bail!("sgan-lstm-pointwise: {what} must be contiguous"),
    }
}

/// Checks `(4h, m)` gates against `(h, m)` states; returns `(h, m)`.
fn pointwise_dims(gates: &Layout, c: &Layout) -> candle_core::Result<(usize, usize)> {
    let (g4, m) = gates.shape().dims2()?;
    let (h, m2) = c.shape().dims2()?;
    if g4 != 4 * h || m != m2 {
        candle_core::bail!(
            "sgan-lstm-pointwise: gates {:?} do not fit state {:?}",
            gates.shape(),
            c.shape()
        );
    }
    Ok((h, m))
}

/// Fused LSTM pointwise op: `(gates (4h, m), c (h, m)) -> [h' ; c'] (2h, m)`.
struct LstmPointwise;

impl CustomOp2 for LstmPointwise {
    fn name(&self) -> &'static str {
        "sgan-lstm-pointwise"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (h, m) = pointwise_dims(l1, l2)?;
        let hm = h * m;
        let gates = f32_slice(s1, l1, "gates")?;
        let c = f32_slice(s2, l2, "c")?;
        let mut out = vec![0f32; 2 * hm];
        pointwise_fwd(gates, c, &mut out, hm);
        Ok((CpuStorage::F32(out), Shape::from((2 * h, m))))
    }

    fn bwd(
        &self,
        gates: &Tensor,
        c: &Tensor,
        _res: &Tensor,
        grad_res: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let h = c.dim(0)?;
        // (4h, m), (h, m), (2h, m) -> (5h, m) = [d gates ; d c]
        let d = gates.apply_op3_no_bwd(c, &grad_res.contiguous()?, &LstmPointwiseBwd)?;
        Ok((Some(d.narrow(0, 0, 4 * h)?), Some(d.narrow(0, 4 * h, h)?)))
    }
}

/// Backward of [`LstmPointwise`]: `(gates, c, d[h' ; c']) -> [d gates ; d c] (5h, m)`; recomputes the
/// activations from the gates.
struct LstmPointwiseBwd;

impl CustomOp3 for LstmPointwiseBwd {
    fn name(&self) -> &'static str {
        "sgan-lstm-pointwise-bwd"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (h, m) = pointwise_dims(l1, l2)?;
        let hm = h * m;
        if l3.shape().dims() != [2 * h, m] {
            candle_core::bail!("sgan-lstm-pointwise-bwd: grad {:?}", l3.shape());
        }
        let gates = f32_slice(s1, l1, "gates")?;
        let c = f32_slice(s2, l2, "c")?;
        let grad = f32_slice(s3, l3, "grad")?;
        let mut out = vec![0f32; 5 * hm];
        pointwise_bwd(gates, c, grad, &mut out, hm);
        Ok((CpuStorage::F32(out), Shape::from((5 * h, m))))
    }
}

// The kernels index equal-length slices with one counter: unlike a 7-way `zip`, this form
// vectorises (about 1.5× faster), hence the `needless_range_loop` allowances.

/// `gates (4·hm) , c (hm) -> out = [h' (hm) ; c' (hm)]`.
#[allow(clippy::needless_range_loop)]
fn pointwise_fwd(gates: &[f32], c: &[f32], out: &mut [f32], hm: usize) {
    let (gi, gf) = (&gates[..hm], &gates[hm..2 * hm]);
    let (gg, go) = (&gates[2 * hm..3 * hm], &gates[3 * hm..4 * hm]);
    let c = &c[..hm];
    let (out_h, out_c) = out.split_at_mut(hm);
    let (out_h, out_c) = (&mut out_h[..hm], &mut out_c[..hm]);
    for k in 0..hm {
        let cn = sigmoid_f32(gf[k]) * c[k] + sigmoid_f32(gi[k]) * tanh_f32(gg[k]);
        out_c[k] = cn;
        out_h[k] = sigmoid_f32(go[k]) * tanh_f32(cn);
    }
}

/// `gates (4·hm), c (hm), grad = [dh' ; dc'] (2·hm) -> out = [d gates (4·hm) ; dc (hm)]`.
#[allow(clippy::needless_range_loop)]
fn pointwise_bwd(gates: &[f32], c: &[f32], grad: &[f32], out: &mut [f32], hm: usize) {
    let (gi, gf) = (&gates[..hm], &gates[hm..2 * hm]);
    let (gg, go) = (&gates[2 * hm..3 * hm], &gates[3 * hm..4 * hm]);
    let c = &c[..hm];
    let (dh, dc_next) = (&grad[..hm], &grad[hm..2 * hm]);
    let (d_i, rest) = out.split_at_mut(hm);
    let (d_f, rest) = rest.split_at_mut(hm);
    let (d_g, rest) = rest.split_at_mut(hm);
    let (d_o, d_c) = rest.split_at_mut(hm);
    let (d_i, d_f, d_g, d_o, d_c) = (
        &mut d_i[..hm],
        &mut d_f[..hm],
        &mut d_g[..hm],
        &mut d_o[..hm],
        &mut d_c[..hm],
    );
    for k in 0..hm {
        let (i, f) = (sigmoid_f32(gi[k]), sigmoid_f32(gf[k]));
        let (g, o) = (tanh_f32(gg[k]), sigmoid_f32(go[k]));
        let tc = tanh_f32(f * c[k] + i * g);
        // total gradient reaching c'
        let dct = dc_next[k] + dh[k] * o * (1.0 - tc * tc);
        d_i[k] = dct * g * i * (1.0 - i);
        d_f[k] = dct * c[k] * f * (1.0 - f);
        d_g[k] = dct * i * (1.0 - g * g);
        d_o[k] = dh[k] * tc * o * (1.0 - o);
        d_c[k] = dct * f;
    }
}
