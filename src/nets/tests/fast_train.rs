//! The fast training step against candle's autograd: on fixed batches of real ETH/UCY windows,
//! for every generator of the SGAN family (with and without the CV-residual decoding), the
//! variety loss (with and without the per-agent term), the winning samples and every parameter's
//! gradient agree (gradients to 1e-4 of each tensor's largest entry).

mod common;

use std::collections::HashMap;

use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use common::{Rng, TestResult, neurosym_weights, reseed};
use neurosym_core::dataset::{EthUcyScene, Split, data_root};
use neurosym_core::window::{SceneWindow, WindowConfig, WindowSet};
use neurosym_nets::fast::{FastGeneratorStep, LossWeights, TrainBuffers};
use neurosym_nets::sgan::config::Decoding;
use neurosym_nets::sgan::{
    Generator, Pooling, SganConfig, agent_variety_loss, l2_loss_samples, variety_loss,
};

const K: usize = 20;

fn windows(scene: EthUcyScene, take: usize) -> TestResult<Vec<SceneWindow>> {
    let all =
        WindowSet::eth_ucy(&data_root(None), scene, Split::Val, WindowConfig::sgan(12))?.windows;
    let step = (all.len() / take).max(1);
    Ok(all.into_iter().step_by(step).take(take).collect())
}

fn flatten(w: &[SceneWindow], cfg: &SganConfig, rng: &mut Rng) -> TestResult<TrainBuffers> {
    let windows: Vec<&SceneWindow> = w.iter().collect();
    let mut f = TrainBuffers::from_windows(&windows, cfg.obs_len, cfg.pred_len);
    if cfg.pooling == Pooling::NeuroSym {
        f.pair_weights = neurosym_weights(rng, &f.sizes, cfg.obs_len)?
            .flatten_all()?
            .to_vec1()?;
    }
    f.noise = rng.normal_vec(f.sizes.len() * K * cfg.noise_dim, 1.0);
    Ok(f)
}

/// Candle's loss (scene variety + `agent` × per-agent variety), winners and gradients,
/// back-propagating through all K samples.
fn candle_reference(
    g: &Generator,
    vars: &VarMap,
    f: &TrainBuffers,
    cfg: &SganConfig,
    agent: f64,
) -> TestResult<(f64, Vec<usize>, HashMap<String, Tensor>)> {
    let s = f.sizes.len();
    let (fake, pred_rel, scenes) = f.candle_forward(g, cfg, K, &Device::Cpu)?;
    let loss = (variety_loss(&fake, &pred_rel, None, &scenes)?
        + (agent_variety_loss(&fake, &pred_rel, &scenes)? * agent)?)?;
    let per_scene = scenes
        .scene_sums(&l2_loss_samples(&fake, &pred_rel, None)?)?
        .to_vec2::<f32>()?;
    let winners = (0..s)
        .map(|sc| {
            (0..K).fold(0, |b, k| {
                if per_scene[k][sc] < per_scene[b][sc] {
                    k
                } else {
                    b
                }
            })
        })
        .collect();
    let grads = loss.backward()?;
    let data = vars.data().lock().map_err(|e| e.to_string())?;
    let mut out = HashMap::new();
    for (name, var) in data.iter() {
        let gr = grads
            .get(var.as_tensor())
            .ok_or_else(|| format!("no gradient for {name}"))?;
        out.insert(name.clone(), gr.clone());
    }
    Ok((loss.to_scalar::<f32>()? as f64, winners, out))
}

fn check(cfg: SganConfig, scene: EthUcyScene, seed: u64, agent: f64) -> TestResult {
    let vars = VarMap::new();
    let g = Generator::new(
        &cfg,
        VarBuilder::from_varmap(&vars, DType::F32, &Device::Cpu),
    )?;
    reseed(&vars, seed)?;
    let mut rng = Rng::new(seed + 100);
    let f = flatten(&windows(scene, 12)?, &cfg, &mut rng)?;
    let (loss, winners, want) = candle_reference(&g, &vars, &f, &cfg, agent)?;
    let tensors = common::varmap_tensors(&vars)?;
    let batch = f.batch(K);
    let mut step = FastGeneratorStep::new();
    let out = step.step(&cfg, &tensors, &batch, LossWeights { l2: 1.0, agent })?;
    let what = format!(
        "{:?}/{:?} on {scene}, agent weight {agent}",
        cfg.pooling, cfg.decoding
    );
    assert_eq!(out.winners, winners, "{what}: winners");
    assert!(
        (out.l2 - loss).abs() <= 1e-5 * loss.abs(),
        "{what}: loss {} vs {loss}",
        out.l2
    );
    let got = step.gradients()?;
    assert_eq!(got.len(), want.len(), "{what}: gradient count");
    for (name, w) in &want {
        let gt = got
            .get(name)
            .ok_or_else(|| format!("{what}: no fast gradient for {name}"))?;
        let scale = w.abs()?.flatten_all()?.max(0)?.to_scalar::<f32>()?;
        let diff = (gt - w)?.abs()?.flatten_all()?.max(0)?.to_scalar::<f32>()?;
        assert!(scale > 0.0, "{what}: {name} has a zero gradient");
        assert!(
            diff <= 1e-4 * scale,
            "{what}: {name}: max diff {diff} (scale {scale})"
        );
    }
    Ok(())
}

fn configs() -> Vec<SganConfig> {
    let mut out = Vec::new();
    for base in [
        SganConfig::sgan_20vp_20(),
        SganConfig::neurosym(),
        SganConfig::sgan_20v_20(),
    ] {
        for decoding in [Decoding::Absolute, Decoding::CvResidual] {
            out.push(SganConfig {
                decoding,
                ..base.clone()
            });
        }
    }
    // speed-gated noise (on real windows many agents are slower than 0.3 m per step)
    out.push(SganConfig {
        decoding: Decoding::CvResidual,
        noise_gate_speed: 0.3,
        ..SganConfig::neurosym()
    });
    out
}

#[test]
fn fast_gradients_equal_candle_autograd_on_hotel() -> TestResult {
    for (i, cfg) in configs().into_iter().enumerate() {
        check(cfg, EthUcyScene::Hotel, 7 + i as u64, 0.0)?;
    }
    Ok(())
}

#[test]
fn fast_gradients_equal_candle_autograd_on_zara1() -> TestResult {
    for (i, cfg) in configs().into_iter().enumerate() {
        check(cfg, EthUcyScene::Zara1, 31 + i as u64, 0.0)?;
    }
    Ok(())
}

/// The per-agent term: each agent decoded again with its own best sample's noise.
#[test]
fn fast_gradients_with_the_agent_term_equal_candle_autograd() -> TestResult {
    let gated = configs().pop().ok_or("no configs")?;
    for (i, cfg) in [SganConfig::sgan_20vp_20(), gated].into_iter().enumerate() {
        check(cfg.clone(), EthUcyScene::Hotel, 61 + i as u64, 0.5)?;
        check(cfg, EthUcyScene::Zara1, 71 + i as u64, 2.0)?;
    }
    Ok(())
}
