//! Gradient tests: one AdamW step (weight decay 0, i.e. Adam) lowers the generator's and the
//! discriminator's loss on a tiny batch, and every variable gets a finite, non-zero gradient.
//! G and D have separate `VarMap`s, as in training.

mod common;

use candle_core::backprop::GradStore;
use candle_core::{DType, Device, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW, VarBuilder, VarMap};
use common::{Rng, TestResult, neurosym_weights, random_walk};
use neurosym_nets::sgan::{
    Discriminator, Generator, Pooling, SceneIndex, SganConfig, discriminator_loss,
    generator_adversarial_loss, variety_loss,
};

const SIZES: [usize; 3] = [3, 2, 4];
const K: usize = 4;

fn adam(varmap: &VarMap, lr: f64) -> TestResult<AdamW> {
    let params = ParamsAdamW {
        lr,
        weight_decay: 0.0,
        ..ParamsAdamW::default()
    };
    Ok(AdamW::new(varmap.all_vars(), params)?)
}

/// Every variable of `varmap` has a gradient, all finite, not all zero.
fn check_grads(varmap: &VarMap, grads: &GradStore, what: &str) -> TestResult {
    let data = varmap.data().lock().map_err(|e| e.to_string())?;
    assert!(!data.is_empty());
    for (name, var) in data.iter() {
        let g = grads
            .get(var.as_tensor())
            .ok_or_else(|| format!("{what}: no gradient for {name}"))?;
        let v = g.flatten_all()?.to_vec1::<f32>()?;
        assert!(
            v.iter().all(|x| x.is_finite()),
            "{what}: non-finite gradient in {name}"
        );
        assert!(
            v.iter().any(|x| *x != 0.0),
            "{what}: zero gradient for {name}"
        );
    }
    Ok(())
}

struct Batch {
    scenes: SceneIndex,
    obs_traj: Tensor,
    obs_rel: Tensor,
    pred_traj: Tensor,
    pred_rel: Tensor,
    weights: Tensor,
}

fn batch(rng: &mut Rng, cfg: &SganConfig) -> TestResult<Batch> {
    let dev = Device::Cpu;
    let scenes = SceneIndex::from_sizes(&SIZES, &dev)?;
    let n = scenes.num_agents();
    let (traj, rel) = random_walk(rng, cfg.seq_len(), n)?;
    Ok(Batch {
        obs_traj: traj.narrow(0, 0, cfg.obs_len)?,
        obs_rel: rel.narrow(0, 0, cfg.obs_len)?,
        pred_traj: traj.narrow(0, cfg.obs_len, cfg.pred_len)?,
        pred_rel: rel.narrow(0, cfg.obs_len, cfg.pred_len)?,
        weights: neurosym_weights(rng, &SIZES, cfg.obs_len)?,
        scenes,
    })
}

/// G step as in SGAN's `generator_step`: variety loss over K samples + adversarial loss of the last
/// sample through D; only G's variables are stepped.
#[test]
fn generator_step_reduces_variety_loss_and_reaches_every_variable() -> TestResult {
    let dev = Device::Cpu;
    for (seed, pooling) in [
        (1u64, Pooling::PoolNet),
        (2, Pooling::NeuroSym),
        (3, Pooling::None),
    ] {
        let cfg = SganConfig {
            pooling,
            ..SganConfig::default()
        };
        let g_vars = VarMap::new();
        let g = Generator::new(&cfg, VarBuilder::from_varmap(&g_vars, DType::F32, &dev))?;
        let d_vars = VarMap::new();
        let d = Discriminator::new(&cfg, VarBuilder::from_varmap(&d_vars, DType::F32, &dev))?;
        common::reseed(&g_vars, seed)?;
        common::reseed(&d_vars, seed + 100)?;
        let mut rng = Rng::new(seed + 200);
        let b = batch(&mut rng, &cfg)?;
        let n = b.scenes.num_agents();
        let noise = rng.normal_tensor(&[K, b.scenes.num_scenes(), cfg.noise_dim], 1.0)?;
        let weights = (pooling == Pooling::NeuroSym).then_some(&b.weights);

        let variety = |g: &Generator| -> TestResult<(Tensor, Tensor)> {
            let fake_rel = g.forward(&b.obs_traj, &b.obs_rel, &b.scenes, weights, &noise)?;
            Ok((
                variety_loss(&fake_rel, &b.pred_rel, None, &b.scenes)?,
                fake_rel,
            ))
        };
        let (l2, fake_rel) = variety(&g)?;
        // adversarial term on the last sample: traj = obs ++ fake
        let last_rel = fake_rel.narrow(1, (K - 1) * n, n)?;
        let last_abs =
            neurosym_nets::sgan::relative_to_abs(&last_rel, &b.obs_traj.get(cfg.obs_len - 1)?)?;
        let traj = Tensor::cat(&[&b.obs_traj, &last_abs], 0)?;
        let traj_rel = Tensor::cat(&[&b.obs_rel, &last_rel], 0)?;
        let scores = d.forward(&traj, &traj_rel, &b.scenes)?;
        let total = (&l2 + generator_adversarial_loss(&scores, 1.0)?)?;

        let grads = total.backward()?;
        check_grads(&g_vars, &grads, &format!("G {pooling:?}"))?;
        let mut opt = adam(&g_vars, 1e-3)?;
        opt.step(&grads)?;

        let before = l2.to_scalar::<f32>()?;
        let after = variety(&g)?.0.to_scalar::<f32>()?;
        println!("G {pooling:?}: variety loss {before:.6} -> {after:.6}");
        assert!(after < before, "G {pooling:?}: {before} -> {after}");
    }
    Ok(())
}

/// D step as in SGAN's `discriminator_step`: fake from G (detached), bce(real, y_r) + bce(fake, 0).
#[test]
fn discriminator_step_reduces_loss_and_reaches_every_variable() -> TestResult {
    let dev = Device::Cpu;
    let cfg = SganConfig::default();
    let g_vars = VarMap::new();
    let g = Generator::new(&cfg, VarBuilder::from_varmap(&g_vars, DType::F32, &dev))?;
    let d_vars = VarMap::new();
    let d = Discriminator::new(&cfg, VarBuilder::from_varmap(&d_vars, DType::F32, &dev))?;
    common::reseed(&g_vars, 7)?;
    common::reseed(&d_vars, 8)?;
    let mut rng = Rng::new(9);
    let b = batch(&mut rng, &cfg)?;
    let noise = rng.normal_tensor(&[1, b.scenes.num_scenes(), cfg.noise_dim], 1.0)?;

    let fake_rel = g
        .forward(&b.obs_traj, &b.obs_rel, &b.scenes, None, &noise)?
        .detach();
    let fake_abs =
        neurosym_nets::sgan::relative_to_abs(&fake_rel, &b.obs_traj.get(cfg.obs_len - 1)?)?;
    let real = (
        Tensor::cat(&[&b.obs_traj, &b.pred_traj], 0)?,
        Tensor::cat(&[&b.obs_rel, &b.pred_rel], 0)?,
    );
    let fake = (
        Tensor::cat(&[&b.obs_traj, &fake_abs], 0)?,
        Tensor::cat(&[&b.obs_rel, &fake_rel], 0)?,
    );
    let y_real = 0.9;
    let loss = |d: &Discriminator| -> TestResult<Tensor> {
        let s_real = d.forward(&real.0, &real.1, &b.scenes)?;
        let s_fake = d.forward(&fake.0, &fake.1, &b.scenes)?;
        Ok(discriminator_loss(&s_real, &s_fake, y_real)?)
    };
    let l = loss(&d)?;
    let grads = l.backward()?;
    check_grads(&d_vars, &grads, "D")?;
    // the detached fake gives G no gradient
    let g_data = g_vars.data().lock().map_err(|e| e.to_string())?;
    assert!(g_data.values().all(|v| grads.get(v.as_tensor()).is_none()));
    let mut opt = adam(&d_vars, 1e-3)?;
    opt.step(&grads)?;
    let (before, after) = (l.to_scalar::<f32>()?, loss(&d)?.to_scalar::<f32>()?);
    println!("D: loss {before:.6} -> {after:.6}");
    assert!(after < before, "D: {before} -> {after}");
    Ok(())
}
