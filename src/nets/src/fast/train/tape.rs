//! Forward passes that keep what their backward needs, and the backward of the layers: the LSTM
//! over a block of rows and steps, and a linear layer followed by a ReLU.

use super::params::{Linear, Lstm};
use crate::fast::simd::{gemm_acc, gemm_tn_acc, lstm_cell, lstm_cell_backward};

/// `v[..len]`, growing `v` if needed (contents unspecified).
pub(super) fn buf(v: &mut Vec<f32>, len: usize) -> &mut [f32] {
    if v.len() < len {
        v.resize(len, 0.0);
    }
    &mut v[..len]
}

/// `out[c] += Σ_r m[r][c]` over the rows of `m` `(rows, out.len())`.
pub(super) fn add_col_sums(m: &[f32], out: &mut [f32]) {
    for row in m.chunks_exact(out.len()) {
        for (o, &v) in out.iter_mut().zip(row) {
            *o += v;
        }
    }
}

/// Fills each row of `out` `(rows, bias.len())` with `bias`.
pub(super) fn fill_rows(out: &mut [f32], bias: &[f32]) {
    for row in out.chunks_exact_mut(bias.len()) {
        row.copy_from_slice(bias);
    }
}

/// `y = x Wᵀ + b` over `rows` rows.
pub(super) fn linear(l: &Linear, x: &[f32], rows: usize, y: &mut [f32]) {
    fill_rows(&mut y[..rows * l.out], &l.b);
    gemm_acc(x, rows, l.inp, &l.wt, l.out, y);
}

/// The backward of `y = x Wᵀ + b` for `rows` rows: `dW += dyᵀ x`, `db += Σ dy`, and, when given,
/// `dx = dy W` (overwritten).
pub(super) fn linear_backward(
    l: &Linear,
    x: &[f32],
    dy: &[f32],
    rows: usize,
    grad: &mut Linear,
    dx: Option<&mut [f32]>,
) {
    let dy = &dy[..rows * l.out];
    gemm_tn_acc(dy, l.out, rows, x, l.inp, &mut grad.w);
    add_col_sums(dy, &mut grad.b);
    if let Some(dx) = dx {
        let dx = &mut dx[..rows * l.inp];
        dx.fill(0.0);
        gemm_acc(dy, rows, l.out, &l.w, l.inp, dx);
    }
}

/// Zeroes `dy` where the ReLU output `y` is 0 (candle passes the gradient where the input is
/// ≥ 0; the two differ only for an input of exactly 0).
pub(super) fn relu_backward(y: &[f32], dy: &mut [f32]) {
    for (d, &v) in dy.iter_mut().zip(y) {
        if v <= 0.0 {
            *d = 0.0;
        }
    }
}

/// An LSTM rolled over `steps` steps for `rows` rows, with what its backward needs: the inputs,
/// the gates before their nonlinearities, and every state (`h`, `c` at index `t + 1` for step t,
/// index 0 the initial state).
#[derive(Debug, Default)]
pub(super) struct LstmTape {
    rows: usize,
    steps: usize,
    x: Vec<f32>,
    gates: Vec<f32>,
    h: Vec<f32>,
    c: Vec<f32>,
    dgates: Vec<f32>,
}

impl LstmTape {
    /// Starts a roll-out of `rows` rows: `h0` `(rows, h)` (or zeros), c0 = 0.
    pub fn start(&mut self, p: &Lstm, rows: usize, steps: usize, h0: Option<&[f32]>) {
        let (h, g4) = (p.h, 4 * p.h);
        self.rows = rows;
        self.steps = steps;
        buf(&mut self.x, steps * rows * p.inp);
        buf(&mut self.gates, steps * rows * g4);
        let hs = buf(&mut self.h, (steps + 1) * rows * h);
        match h0 {
            Some(h0) => hs[..rows * h].copy_from_slice(&h0[..rows * h]),
            None => hs[..rows * h].fill(0.0),
        }
        buf(&mut self.c, (steps + 1) * rows * h)[..rows * h].fill(0.0);
    }

    /// The input of step `t`, `(rows, inp)`, for the caller to fill before [`LstmTape::step`].
    pub fn input_mut(&mut self, p: &Lstm, t: usize) -> &mut [f32] {
        let len = self.rows * p.inp;
        &mut self.x[t * len..][..len]
    }

    /// `h` after step `t` (`t = None`: the initial state), `(rows, h)`.
    pub fn h(&self, p: &Lstm, t: Option<usize>) -> &[f32] {
        let len = self.rows * p.h;
        let i = t.map_or(0, |t| t + 1);
        &self.h[i * len..][..len]
    }

    /// Runs step `t` on the input set with [`LstmTape::input_mut`].
    pub fn step(&mut self, p: &Lstm, t: usize) {
        let (rows, h, g4) = (self.rows, p.h, 4 * p.h);
        let gates = &mut self.gates[t * rows * g4..][..rows * g4];
        fill_rows(gates, &p.bias);
        gemm_acc(
            &self.x[t * rows * p.inp..][..rows * p.inp],
            rows,
            p.inp,
            &p.w_ih_t,
            g4,
            gates,
        );
        let (h_prev, h_next) = self.h.split_at_mut((t + 1) * rows * h);
        let h_prev = &h_prev[t * rows * h..];
        gemm_acc(h_prev, rows, h, &p.w_hh_t, g4, gates);
        let (c_prev, c_next) = self.c.split_at_mut((t + 1) * rows * h);
        let c_next = &mut c_next[..rows * h];
        c_next.copy_from_slice(&c_prev[t * rows * h..]);
        lstm_cell(gates, c_next, &mut h_next[..rows * h], rows, h);
    }

    /// The backward of step `t`: `dh` `(rows, h)` holds dL/dh_t on entry and dL/dh_{t−1} on exit
    /// (the recurrent part only; the caller adds other uses of h_{t−1}), `dc` likewise for c;
    /// `dx` receives dL/dx_t `(rows, inp)`; the parameter gradients accumulate in `grad`.
    pub fn backward_step(
        &mut self,
        p: &Lstm,
        t: usize,
        dh: &mut [f32],
        dc: &mut [f32],
        dx: &mut [f32],
        grad: &mut Lstm,
    ) {
        let (rows, h, g4) = (self.rows, p.h, 4 * p.h);
        let gates = &self.gates[t * rows * g4..][..rows * g4];
        let c_prev = &self.c[t * rows * h..][..rows * h];
        let c_next = &self.c[(t + 1) * rows * h..][..rows * h];
        let dg = buf(&mut self.dgates, rows * g4);
        lstm_cell_backward(
            gates,
            c_prev,
            c_next,
            &dh[..rows * h],
            &mut dc[..rows * h],
            dg,
            h,
        );
        let x = &self.x[t * rows * p.inp..][..rows * p.inp];
        let h_prev = &self.h[t * rows * h..][..rows * h];
        gemm_tn_acc(dg, g4, rows, x, p.inp, &mut grad.w_ih);
        gemm_tn_acc(dg, g4, rows, h_prev, h, &mut grad.w_hh);
        add_col_sums(dg, &mut grad.b_ih);
        add_col_sums(dg, &mut grad.b_hh);
        let dx = &mut dx[..rows * p.inp];
        dx.fill(0.0);
        gemm_acc(dg, rows, g4, &p.w_ih, p.inp, dx);
        let dh = &mut dh[..rows * h];
        dh.fill(0.0);
        gemm_acc(dg, rows, g4, &p.w_hh, h, dh);
    }
}
