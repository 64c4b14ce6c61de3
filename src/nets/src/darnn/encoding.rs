//! What the network's inputs and outputs mean ([`Encoding`]), and the conversion of cluster windows
//! (absolute robot-frame metres) to and from it.
//!
//! - [`Encoding::Absolute`] (spec §8.6, the paper's): the series, the centre history and the targets
//!   are the windows' absolute coordinates; the prediction is the decoder's output.
//! - [`Encoding::Displacement`]: everything is relative to the centre's last observed position o
//!   (frame r + T − 1) and divided by train-split scales stored in the model file: member series
//!   `(p − o) / input_scale` (real members only; a member absent at a frame, stored as (0, 0), stays
//!   0; padding stays 0), centre history `(y − o) / output_scale`. The decoder's output is added to a
//!   prior in the same units, `prior_k = k·v / output_scale` (k = 1..H, v the centre's last observed
//!   displacement for [`Prior::Cv`], 0 for [`Prior::Zero`]), and the forecast in metres is
//!   `o + k·v + output_scale · (ŷ_k − prior_k)`. The output layer starts at 0
//!   ([`super::init::zero_output_layer`]), so an untrained model's forecast is exactly the prior's.

use candle_core::{Device, Tensor};
use neurosym_core::cluster::ClusterWindow;
use serde::{Deserialize, Serialize};

use super::{Darnn, DarnnBatch, DarnnConfig};
use crate::{Error, Result};

/// Windows per forward in [`predict_windows`].
const CHUNK: usize = 512;

/// The motion a displacement model's output is added to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Prior {
    /// Constant velocity: the centre's last observed displacement repeated.
    Cv,
    /// No motion: the centre stays at its last observed position.
    Zero,
}

/// The meaning of the network's inputs and outputs (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Encoding {
    /// Absolute robot-frame metres in and out (spec §8.6).
    #[default]
    Absolute,
    /// Relative to the centre's last observed position, normalised, output added to a prior.
    Displacement {
        /// The prior the output is added to.
        prior: Prior,
        /// Metres per input unit of the member series (train-split RMS).
        input_scale: f64,
        /// Metres per output unit of the history, prior and forecast (train-split RMS of the
        /// targets' residual to the prior).
        output_scale: f64,
    },
}

/// One window in the network's units.
#[derive(Debug, Clone, PartialEq)]
pub struct EncodedWindow {
    /// Series, (N, T).
    pub x: Vec<f32>,
    /// Centre history, (T − 1, 2).
    pub y_hist: Vec<f32>,
    /// Targets, (H, 2) (empty when the window has none).
    pub target: Vec<f32>,
    /// The prior, (H, 2) at the model's H; empty for [`Encoding::Absolute`].
    pub prior: Vec<f32>,
}

/// The centre's last observed position and displacement of a window.
fn origin_velocity(w: &ClusterWindow) -> Result<([f64; 2], [f64; 2])> {
    let t = w.observed.len();
    if t < 2 {
        return Err(Error::Input(format!(
            "window of centre {} has {t} observed positions (< 2)",
            w.centre_id
        )));
    }
    let (a, b) = (w.observed[t - 2], w.observed[t - 1]);
    Ok((b, [b[0] - a[0], b[1] - a[1]]))
}

impl Encoding {
    /// Checks the scales (finite, > 0).
    pub fn validate(&self) -> Result<()> {
        if let Encoding::Displacement {
            input_scale,
            output_scale,
            ..
        } = self
            && !(input_scale.is_finite()
                && *input_scale > 0.0
                && output_scale.is_finite()
                && *output_scale > 0.0)
        {
            return Err(Error::Config(format!(
                "encoding scales must be finite and > 0: input {input_scale}, output {output_scale}"
            )));
        }
        Ok(())
    }

    /// The displacement encoding with `prior` and the scales of the training windows `train`:
    /// `input_scale` the RMS of the real members' present coordinates relative to the centre's last
    /// observed position, `output_scale` the RMS of the targets' residual to the prior.
    pub fn fit(train: &[ClusterWindow], prior: Prior) -> Result<Self> {
        let (mut in_sq, mut in_n, mut out_sq, mut out_n) = (0f64, 0usize, 0f64, 0usize);
        for w in train {
            let (o, v) = origin_velocity(w)?;
            let v = Self::velocity(prior, v);
            let (n, t) = (w.mask.len() / 2, w.observed.len());
            for m in (0..n).filter(|&m| w.mask[m] > 0.0) {
                for i in 0..t {
                    let (px, py) = (w.x[m * t + i] as f64, w.x[(n + m) * t + i] as f64);
                    if px != 0.0 || py != 0.0 {
                        in_sq += (px - o[0]).powi(2) + (py - o[1]).powi(2);
                        in_n += 2;
                    }
                }
            }
            for (k, p) in w.target.chunks(2).enumerate() {
                let s = (k + 1) as f64;
                out_sq += (p[0] as f64 - o[0] - s * v[0]).powi(2)
                    + (p[1] as f64 - o[1] - s * v[1]).powi(2);
                out_n += 2;
            }
        }
        let enc = Encoding::Displacement {
            prior,
            input_scale: (in_sq / in_n.max(1) as f64).sqrt(),
            output_scale: (out_sq / out_n.max(1) as f64).sqrt(),
        };
        enc.validate()?;
        Ok(enc)
    }

    /// The prior's motion per step (metres) of a window.
    fn velocity(prior: Prior, v: [f64; 2]) -> [f64; 2] {
        match prior {
            Prior::Cv => v,
            Prior::Zero => [0.0, 0.0],
        }
    }

    /// `w` in the network's units, with a prior of `h` steps.
    pub fn encode(&self, w: &ClusterWindow, h: usize) -> Result<EncodedWindow> {
        let Encoding::Displacement {
            prior,
            input_scale,
            output_scale,
        } = *self
        else {
            return Ok(EncodedWindow {
                x: w.x.clone(),
                y_hist: w.y_hist.clone(),
                target: w.target.clone(),
                prior: Vec::new(),
            });
        };
        let (o, v) = origin_velocity(w)?;
        let v = Self::velocity(prior, v);
        let n = w.mask.len();
        let t = w.observed.len();
        if !n.is_multiple_of(2) || w.x.len() != n * t {
            return Err(Error::Input(format!(
                "window of centre {} does not fit {n} series x {t} frames",
                w.centre_id
            )));
        }
        let members = n / 2;
        let mut x = vec![0f32; n * t];
        for m in (0..members).filter(|&m| w.mask[m] > 0.0) {
            for i in 0..t {
                let (px, py) = (w.x[m * t + i], w.x[(members + m) * t + i]);
                if px == 0.0 && py == 0.0 {
                    continue;
                }
                x[m * t + i] = ((px as f64 - o[0]) / input_scale) as f32;
                x[(members + m) * t + i] = ((py as f64 - o[1]) / input_scale) as f32;
            }
        }
        let rel = |pts: &[f32]| -> Vec<f32> {
            pts.chunks(2)
                .flat_map(|p| {
                    [
                        ((p[0] as f64 - o[0]) / output_scale) as f32,
                        ((p[1] as f64 - o[1]) / output_scale) as f32,
                    ]
                })
                .collect()
        };
        let prior = (1..=h)
            .flat_map(|k| {
                let k = k as f64;
                [
                    (k * v[0] / output_scale) as f32,
                    (k * v[1] / output_scale) as f32,
                ]
            })
            .collect();
        Ok(EncodedWindow {
            x,
            y_hist: rel(&w.y_hist),
            target: rel(&w.target),
            prior,
        })
    }

    /// Forecasts in metres, (windows, H, 2) row-major, from the network's `pred` and the batch's
    /// `prior` (both (windows, H, 2) in its units; `prior` unused for [`Encoding::Absolute`]).
    pub fn decode(
        &self,
        windows: &[&ClusterWindow],
        pred: &[f32],
        prior: &[f32],
        h: usize,
    ) -> Result<Vec<f32>> {
        let Encoding::Displacement {
            prior: kind,
            output_scale,
            ..
        } = *self
        else {
            return Ok(pred.to_vec());
        };
        if pred.len() != windows.len() * h * 2 || prior.len() != pred.len() {
            return Err(Error::Input(format!(
                "{} predictions / {} prior values for {} windows x {h} steps",
                pred.len(),
                prior.len(),
                windows.len()
            )));
        }
        let mut out = Vec::with_capacity(pred.len());
        for (i, w) in windows.iter().enumerate() {
            let (o, v) = origin_velocity(w)?;
            let v = Self::velocity(kind, v);
            for k in 0..h {
                let at = (i * h + k) * 2;
                let s = (k + 1) as f64;
                for c in 0..2 {
                    let residual = (pred[at + c] - prior[at + c]) as f64;
                    out.push((o[c] + v[c] * s + output_scale * residual) as f32);
                }
            }
        }
        Ok(out)
    }
}

/// Forecasts of `net` for `windows` in metres, (windows, horizon, 2) row-major (`horizon` ≤ the
/// model's H for a displacement encoding, whose prior has H steps).
pub fn predict_windows(
    net: &Darnn,
    windows: &[&ClusterWindow],
    horizon: usize,
    dev: &Device,
) -> Result<Vec<f32>> {
    let cfg: &DarnnConfig = net.config();
    let mut out = Vec::with_capacity(windows.len() * horizon * 2);
    for chunk in windows.chunks(CHUNK) {
        let b = DarnnBatch::from_windows(chunk, cfg, dev)?;
        let pred = net.forward(&b, horizon)?.pred;
        let prior = match &b.prior {
            Some(p) => p.narrow(1, 0, horizon)?.flatten_all()?.to_vec1::<f32>()?,
            None => Vec::new(),
        };
        let pred = pred.flatten_all()?.to_vec1::<f32>()?;
        out.extend(cfg.encoding.decode(chunk, &pred, &prior, horizon)?);
    }
    Ok(out)
}

/// The prior of a batch, (B, H, 2), or `None` for [`Encoding::Absolute`].
pub(super) fn prior_tensor(
    encoded: &[EncodedWindow],
    h: usize,
    dev: &Device,
) -> Result<Option<Tensor>> {
    if encoded.is_empty() || encoded.iter().any(|e| e.prior.is_empty()) {
        return Ok(None);
    }
    let values: Vec<f32> = encoded
        .iter()
        .flat_map(|e| e.prior.iter().copied())
        .collect();
    Ok(Some(Tensor::from_vec(values, (encoded.len(), h, 2), dev)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::darnn::init::{tf_init, zero_output_layer};
    use candle_core::DType;
    use candle_nn::{VarBuilder, VarMap};
    use neurosym_core::rng::Rng;

    fn window() -> ClusterWindow {
        // n* = 2 (N = 4), T = 3, H = 2: centre moving +x, one member, no padding.
        ClusterWindow {
            centre_id: 1,
            start: 0,
            x: vec![1.0, 2.0, 3.0, 5.0, 0.0, 5.0, 1.0, 1.0, 1.0, 2.0, 0.0, 2.0],
            alpha: vec![1.0; 12],
            mask: vec![1.0; 4],
            y_hist: vec![2.0, 1.0, 3.0, 1.0],
            target: vec![4.0, 1.5, 5.0, 1.0],
            observed: vec![[1.0, 1.0], [2.0, 1.0], [3.0, 1.0]],
        }
    }

    fn displacement(prior: Prior) -> Encoding {
        Encoding::Displacement {
            prior,
            input_scale: 2.0,
            output_scale: 0.5,
        }
    }

    #[test]
    fn displacement_encoding_is_relative_to_the_last_observed_position() -> Result<()> {
        let e = displacement(Prior::Cv).encode(&window(), 2)?;
        // x: (p − (3, 1)) / 2; the member's frame 1 is (0, 0) = absent and stays 0.
        assert_eq!(
            e.x,
            vec![-1.0, -0.5, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.5]
        );
        assert_eq!(e.y_hist, vec![-2.0, 0.0, 0.0, 0.0]);
        assert_eq!(e.target, vec![2.0, 1.0, 4.0, 0.0]);
        assert_eq!(e.prior, vec![2.0, 0.0, 4.0, 0.0]);
        assert_eq!(
            displacement(Prior::Zero).encode(&window(), 2)?.prior,
            vec![0.0; 4]
        );
        let abs = Encoding::Absolute.encode(&window(), 2)?;
        assert_eq!((abs.x, abs.prior), (window().x, vec![]));
        Ok(())
    }

    #[test]
    fn decoding_the_prior_gives_the_prior_in_metres() -> Result<()> {
        let w = window();
        for (prior, want) in [
            (Prior::Cv, vec![4.0, 1.0, 5.0, 1.0]),
            (Prior::Zero, vec![3.0, 1.0, 3.0, 1.0]),
        ] {
            let enc = displacement(prior);
            let p = enc.encode(&w, 2)?.prior;
            assert_eq!(enc.decode(&[&w], &p, &p, 2)?, want);
            // The target in the network's units decodes to the target.
            let t = enc.encode(&w, 2)?.target;
            assert_eq!(enc.decode(&[&w], &t, &p, 2)?, w.target);
        }
        assert!(
            displacement(Prior::Cv)
                .decode(&[&w], &[0.0], &[0.0], 2)
                .is_err()
        );
        // Fitted scales: RMS of the relative member coordinates and of the residual to the prior.
        let Encoding::Displacement {
            input_scale,
            output_scale,
            ..
        } = Encoding::fit(std::slice::from_ref(&w), Prior::Cv)?
        else {
            return Err(Error::Config("not a displacement encoding".into()));
        };
        // Relative coordinates of the 5 present positions (member 1 is absent at frame 1).
        let rel: [f64; 10] = [-2.0, 0.0, -1.0, 0.0, 0.0, 0.0, 2.0, 1.0, 2.0, 1.0];
        let want_in = (rel.iter().map(|v| v * v).sum::<f64>() / 10.0).sqrt();
        assert!((input_scale - want_in).abs() < 1e-12, "{input_scale}");
        // Residuals to CV: (0, 0.5), (0, 0).
        assert!((output_scale - (0.25f64 / 4.0).sqrt()).abs() < 1e-12);
        assert!(Encoding::fit(&[], Prior::Cv).is_err());
        let bad = Encoding::Displacement {
            prior: Prior::Cv,
            input_scale: 0.0,
            output_scale: 1.0,
        };
        assert!(bad.validate().is_err());
        Ok(())
    }

    #[test]
    fn an_untrained_displacement_model_forecasts_exactly_its_prior() -> Result<()> {
        let w = window();
        let other = ClusterWindow {
            observed: vec![[0.5, 2.0], [0.7, 1.9], [0.75, 2.25]],
            ..window()
        };
        for (prior, alpha) in [(Prior::Cv, false), (Prior::Zero, true), (Prior::Cv, true)] {
            let cfg = DarnnConfig {
                n_star: 2,
                obs_len: 3,
                pred_len: 2,
                enc_hidden: 8,
                dec_hidden: 6,
                input_attention: true,
                alpha_scaling: alpha,
                radius: 3.7,
                static_objects: vec![],
                encoding: Encoding::Displacement {
                    prior,
                    input_scale: 1.7,
                    output_scale: 0.3,
                },
            };
            let vm = VarMap::new();
            let net = Darnn::new(&cfg, VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu))?;
            tf_init(&vm, &mut Rng::new(5))?;
            let before = predict_windows(&net, &[&w, &other], 2, &Device::Cpu)?;
            zero_output_layer(&vm)?;
            let got = predict_windows(&net, &[&w, &other], 2, &Device::Cpu)?;
            let mut want = Vec::new();
            for win in [&w, &other] {
                let (o, v) = origin_velocity(win)?;
                let v = Encoding::velocity(prior, v);
                for k in 1..=2 {
                    let k = k as f64;
                    want.extend([(o[0] + v[0] * k) as f32, (o[1] + v[1] * k) as f32]);
                }
            }
            assert_eq!(got, want, "{prior:?}");
            // The random output layer is what made it differ: the test can fail.
            assert_ne!(before, want);
            // A horizon beyond the prior's H is refused.
            assert!(predict_windows(&net, &[&w], 3, &Device::Cpu).is_err());
        }
        Ok(())
    }
}
