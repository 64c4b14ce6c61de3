//! Unit tests of the SGAN building blocks: scene index, batched max, NeuroSyM pooling against a naive loop,
//! discriminator, losses and the training init.

mod common;

use candle_core::{DType, Device, Tensor, Var};
use candle_nn::{VarBuilder, VarMap};
use common::{Rng, TestResult, max_abs_diff, neurosym_weights, random_walk};
use neurosym_nets::sgan::lstm::Lstm;
use neurosym_nets::sgan::neurosym_pool::NeuroSymPool;
use neurosym_nets::sgan::{
    Discriminator, DiscriminatorType, Generator, SceneIndex, SganConfig, agent_variety_loss,
    bce_loss, discriminator_loss, generator_adversarial_loss, l2_loss_raw, variety_loss,
};

fn var(varmap: &VarMap, name: &str) -> TestResult<Tensor> {
    let data = varmap.data().lock().map_err(|e| e.to_string())?;
    Ok(data
        .get(name)
        .ok_or_else(|| format!("no variable {name}"))?
        .as_tensor()
        .clone())
}

#[test]
fn scene_index_pair_order() -> TestResult {
    let s = SceneIndex::from_sizes(&[2, 3], &Device::Cpu)?;
    assert_eq!(s.num_agents(), 5);
    assert_eq!(s.num_scenes(), 2);
    assert_eq!(s.num_pairs(), 13);
    assert_eq!(s.pair_offsets(), &[0, 4]);
    assert_eq!(s.ranges(), &[(0, 2), (2, 5)]);
    assert_eq!(
        s.pair_ego().to_vec1::<u32>()?,
        [0, 0, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4]
    );
    assert_eq!(
        s.pair_neighbour().to_vec1::<u32>()?,
        [0, 1, 0, 1, 2, 3, 4, 2, 3, 4, 2, 3, 4]
    );
    assert_eq!(s.agent_scene().to_vec1::<u32>()?, [0, 0, 1, 1, 1]);
    assert_eq!(
        s.membership().to_vec2::<f32>()?,
        [[1., 1., 0., 0., 0.], [0., 0., 1., 1., 1.]]
    );
    // seq_start_end tensors and bad ranges
    let sse = Tensor::new(&[[0i64, 2], [2, 5]], &Device::Cpu)?;
    assert_eq!(SceneIndex::from_seq_start_end(&sse)?.ranges(), s.ranges());
    assert!(SceneIndex::new(&[(0, 2), (3, 4)], &Device::Cpu).is_err());
    assert!(SceneIndex::new(&[(0, 0)], &Device::Cpu).is_err());
    assert!(SceneIndex::new(&[(1, 3)], &Device::Cpu).is_err());
    Ok(())
}

/// The padded gather + max equals a naive per-scene, per-ego max (mixed sizes and uniform sizes).
#[test]
fn padded_max_equals_naive_max() -> TestResult {
    let mut rng = Rng::new(7);
    for sizes in [vec![3, 1, 5, 2], vec![4, 4, 4], vec![1], vec![6, 2]] {
        let s = SceneIndex::from_sizes(&sizes, &Device::Cpu)?;
        let c = 5;
        // non-negative pair values, as after a final ReLU
        let values = rng.normal_tensor(&[s.num_pairs(), c], 1.0)?.relu()?;
        let got = s.max_over_neighbours(&values)?.to_vec2::<f32>()?;
        let v = values.to_vec2::<f32>()?;
        let mut want = Vec::new();
        for (&(start, end), &off) in s.ranges().iter().zip(s.pair_offsets()) {
            let p = end - start;
            for i in 0..p {
                let mut m = vec![f32::NEG_INFINITY; c];
                for j in 0..p {
                    for (mk, x) in m.iter_mut().zip(&v[off + i * p + j]) {
                        *mk = mk.max(*x);
                    }
                }
                want.push(m);
            }
        }
        assert_eq!(got, want, "sizes {sizes:?}");
    }
    Ok(())
}

fn linear_ref(w: &[Vec<f32>], b: &[f32], x: &[f32]) -> Vec<f32> {
    w.iter()
        .zip(b)
        .map(|(row, bi)| row.iter().zip(x).map(|(a, c)| a * c).sum::<f32>() + bi)
        .collect()
}

fn relu(v: Vec<f32>) -> Vec<f32> {
    v.into_iter().map(|x| x.max(0.0)).collect()
}

/// NeuroSyM pooling against a naive loop written from spec §5.2, with tiny random weights.
#[test]
fn neurosym_pool_matches_naive_loop() -> TestResult {
    let (t_len, emb, h, mlp, bottleneck) = (3, 4, 5, 6, 3);
    let sizes = [2, 3, 1];
    let dev = Device::Cpu;
    let varmap = VarMap::new();
    let vb = VarBuilder::from_varmap(&varmap, DType::F32, &dev);
    let pool = NeuroSymPool::new(t_len, emb, h, mlp, bottleneck, vb.pp("pool"))?;
    common::reseed(&varmap, 11)?;
    let phi_w = var(&varmap, "pool.spatial_embedding.weight")?.to_vec2::<f32>()?;
    let phi_b = var(&varmap, "pool.spatial_embedding.bias")?.to_vec1::<f32>()?;
    let w1 = var(&varmap, "pool.mlp_pre_pool.0.weight")?.to_vec2::<f32>()?;
    let b1 = var(&varmap, "pool.mlp_pre_pool.0.bias")?.to_vec1::<f32>()?;
    let w2 = var(&varmap, "pool.mlp_pre_pool.2.weight")?.to_vec2::<f32>()?;
    let b2 = var(&varmap, "pool.mlp_pre_pool.2.bias")?.to_vec1::<f32>()?;
    assert_eq!(w1[0].len(), t_len * emb + h);

    let mut rng = Rng::new(12);
    let scenes = SceneIndex::from_sizes(&sizes, &dev)?;
    let n = scenes.num_agents();
    let (x, _) = random_walk(&mut rng, t_len, n)?;
    let hs = rng.normal_tensor(&[n, h], 1.0)?;
    let ones = Tensor::ones((scenes.num_pairs(), t_len), DType::F32, &dev)?;
    let random_w = neurosym_weights(&mut rng, &sizes, t_len)?;
    let xv = x.to_vec3::<f32>()?;
    let hv = hs.to_vec2::<f32>()?;

    for weights in [&ones, &random_w] {
        let got = pool.forward(&hs, &x, weights, &scenes)?;
        let wv = weights.to_vec2::<f32>()?;
        let mut want = Vec::new();
        for (&(start, end), &off) in scenes.ranges().iter().zip(scenes.pair_offsets()) {
            let p = end - start;
            for i in 0..p {
                let mut best = vec![f32::NEG_INFINITY; bottleneck];
                for j in 0..p {
                    let r = off + i * p + j;
                    let mut z = Vec::new();
                    for t in 0..t_len {
                        let d = [
                            xv[t][start + j][0] - xv[t][start + i][0],
                            xv[t][start + j][1] - xv[t][start + i][1],
                        ];
                        z.extend(
                            linear_ref(&phi_w, &phi_b, &d)
                                .into_iter()
                                .map(|e| wv[r][t] * e),
                        );
                    }
                    z.extend_from_slice(&hv[start + j]);
                    let m = relu(linear_ref(&w2, &b2, &relu(linear_ref(&w1, &b1, &z))));
                    for (bk, mk) in best.iter_mut().zip(m) {
                        *bk = bk.max(mk);
                    }
                }
                want.push(best);
            }
        }
        let want = Tensor::new(want, &dev)?;
        let d = max_abs_diff(&got, &want)?;
        assert!(d < 1e-5, "neurosym pool vs naive loop: {d}");
    }
    Ok(())
}

/// The self pair embeds phi's bias whatever the positions; neighbours at t = 0 (W = 0) contribute zeros,
/// so the positions at t = 0 never matter, and weights do at t ≥ 1.
#[test]
fn neurosym_pool_self_pair_and_first_step() -> TestResult {
    let dev = Device::Cpu;
    let cfg = SganConfig::neurosym();
    let varmap = VarMap::new();
    let pool = NeuroSymPool::new(
        cfg.obs_len,
        cfg.embedding_dim,
        cfg.encoder_h_dim_g,
        cfg.pool_mlp_dim,
        cfg.bottleneck_dim,
        VarBuilder::from_varmap(&varmap, DType::F32, &dev),
    )?;
    common::reseed(&varmap, 3)?;
    let mut rng = Rng::new(4);
    let t_len = cfg.obs_len;

    // a one-agent scene: only the self pair, so the output ignores the positions entirely
    let single = SceneIndex::from_sizes(&[1], &dev)?;
    let h1 = rng.normal_tensor(&[1, cfg.encoder_h_dim_g], 1.0)?;
    let w1 = Tensor::ones((1, t_len), DType::F32, &dev)?;
    let (xa, _) = random_walk(&mut rng, t_len, 1)?;
    let (xb, _) = random_walk(&mut rng, t_len, 1)?;
    let a = pool.forward(&h1, &xa, &w1, &single)?;
    let b = pool.forward(&h1, &xb, &w1, &single)?;
    assert_eq!(max_abs_diff(&a, &b)?, 0.0);

    // a 4-agent scene with proper NeuroSyM weights: moving everybody at t = 0 changes nothing
    let sizes = [4];
    let scenes = SceneIndex::from_sizes(&sizes, &dev)?;
    let h = rng.normal_tensor(&[4, cfg.encoder_h_dim_g], 1.0)?;
    let w = neurosym_weights(&mut rng, &sizes, t_len)?;
    let (x, _) = random_walk(&mut rng, t_len, 4)?;
    let base = pool.forward(&h, &x, &w, &scenes)?;
    let shift_t = |t: usize, rng: &mut Rng| -> TestResult<Tensor> {
        let noise = rng.normal_tensor(&[1, 4, 2], 1.0)?;
        let mut parts = Vec::new();
        for s in 0..t_len {
            let row = x.narrow(0, s, 1)?;
            parts.push(if s == t { (row + &noise)? } else { row });
        }
        Ok(Tensor::cat(&parts, 0)?)
    };
    let moved0 = pool.forward(&h, &shift_t(0, &mut rng)?, &w, &scenes)?;
    assert!(max_abs_diff(&base, &moved0)? < 1e-6);
    let moved3 = pool.forward(&h, &shift_t(3, &mut rng)?, &w, &scenes)?;
    assert!(max_abs_diff(&base, &moved3)? > 1e-4);
    Ok(())
}

#[test]
fn discriminator_scores_shape_and_sign() -> TestResult {
    let dev = Device::Cpu;
    let mut rng = Rng::new(5);
    for d_type in [DiscriminatorType::Global, DiscriminatorType::Local] {
        let cfg = SganConfig {
            d_type,
            ..SganConfig::default()
        };
        let varmap = VarMap::new();
        let d = Discriminator::new(&cfg, VarBuilder::from_varmap(&varmap, DType::F32, &dev))?;
        let scenes = SceneIndex::from_sizes(&[3, 2, 4], &dev)?;
        let (traj, rel) = random_walk(&mut rng, cfg.seq_len(), 9)?;
        let scores = d.forward(&traj, &rel, &scenes)?;
        assert_eq!(scores.dims(), &[9, 1]);
        assert!(
            scores
                .flatten_all()?
                .to_vec1::<f32>()?
                .iter()
                .all(|s| *s >= 0.0)
        );
        // names of the parameters
        let data = varmap.data().lock().map_err(|e| e.to_string())?;
        assert!(data.contains_key("real_classifier.2.weight"));
        assert_eq!(
            data.contains_key("pool_net.mlp_pre_pool.2.weight"),
            d_type == DiscriminatorType::Global
        );
        if d_type == DiscriminatorType::Global {
            assert_eq!(data["pool_net.mlp_pre_pool.0.weight"].dims(), &[512, 64]);
            assert_eq!(data["pool_net.mlp_pre_pool.2.weight"].dims(), &[48, 512]);
        }
        assert_eq!(data["encoder.encoder.weight_hh_l0"].dims(), &[192, 48]);
    }
    Ok(())
}

#[test]
fn bce_losses_match_hand_values() -> TestResult {
    let x = Tensor::new(&[[0f32], [1.], [2.], [-1.]], &Device::Cpu)?;
    // mean over x of max(x,0) − x·y + ln(1 + e^−|x|)
    let close = |t: Tensor, v: f32| -> TestResult {
        let got = t.to_scalar::<f32>()?;
        assert!((got - v).abs() < 1e-6, "{got} vs {v}");
        Ok(())
    };
    close(bce_loss(&x, 1.0)?, 0.611_649_6)?;
    close(bce_loss(&x, 0.0)?, 1.111_649_6)?;
    close(bce_loss(&x, 0.8)?, 0.711_649_6)?;
    close(discriminator_loss(&x, &x, 1.0)?, 0.611_649_6 + 1.111_649_6)?;
    close(generator_adversarial_loss(&x, 0.8)?, 0.711_649_6)?;
    Ok(())
}

#[test]
fn l2_loss_matches_hand_values() -> TestResult {
    let dev = Device::Cpu;
    // (T = 2, n = 2, 2); truth 0
    let pred = Tensor::new(&[[[1f32, 2.], [3., 0.]], [[0., 1.], [1., 1.]]], &dev)?;
    let gt = pred.zeros_like()?;
    assert_eq!(
        l2_loss_raw(&pred, &gt, None)?.to_vec1::<f32>()?,
        [6.0, 11.0]
    );
    let mask = Tensor::new(&[[1f32, 0.], [1., 1.]], &dev)?; // (n, T)
    assert_eq!(
        l2_loss_raw(&pred, &gt, Some(&mask))?.to_vec1::<f32>()?,
        [5.0, 11.0]
    );
    Ok(())
}

/// Samples `(t_len, k·n, 2)` whose sample s, agent a is `v[s][a]` at every step, in x and y.
fn constant_samples<const N: usize>(v: &[[f32; N]], t_len: usize) -> TestResult<Tensor> {
    let mut data = Vec::new();
    for _ in 0..t_len {
        for vs in v {
            for &va in vs {
                data.extend([va, va]);
            }
        }
    }
    Ok(Tensor::from_vec(
        data,
        (t_len, v.len() * N, 2),
        &Device::Cpu,
    )?)
}

/// Scene 0 (1 agent) is best with sample 1, scene 1 (2 agents) with sample 2; per-agent mins would differ.
#[test]
fn variety_loss_picks_min_sample_per_scene() -> TestResult {
    let dev = Device::Cpu;
    let scenes = SceneIndex::from_sizes(&[1, 2], &dev)?;
    let t_len = 2;
    // value of sample s, agent a (constant over t and xy): per-agent L = 2·2·v²
    let v = [[3f32, 1., 1.], [1., 2., 2.], [2., 0.5, 0.]];
    let fake = constant_samples(&v, t_len)?;
    let gt = Tensor::zeros((t_len, 3, 2), DType::F32, &dev)?;
    // scene 0: L = [36, 4, 16] -> 4 / (1·2); scene 1: [8, 32, 1] -> 1 / (2·2)
    let loss = variety_loss(&fake, &gt, None, &scenes)?.to_scalar::<f32>()?;
    assert!((loss - 2.25).abs() < 1e-6, "{loss}");
    let ones = Tensor::ones((3, t_len), DType::F32, &dev)?;
    let masked = variety_loss(&fake, &gt, Some(&ones), &scenes)?.to_scalar::<f32>()?;
    assert!((masked - 2.25).abs() < 1e-6, "{masked}");
    Ok(())
}

#[test]
fn agent_variety_loss_picks_min_sample_per_agent() -> TestResult {
    let dev = Device::Cpu;
    let scenes = SceneIndex::from_sizes(&[1, 2], &dev)?;
    let t_len = 2;
    // value of sample s, agent a (constant over t and xy): per-agent L = 2·2·v²
    let v = [[3f32, 1., 2.], [1., 2., 0.5], [2., 0.5, 1.]];
    let fake = constant_samples(&v, t_len)?;
    let gt = Tensor::zeros((t_len, 3, 2), DType::F32, &dev)?;
    // scene 0: agent 0 best 4 -> 4 / (1·2); scene 1: agents 1 and 2 best 1 each (samples 2 and 1)
    // -> 2 / (2·2); the scene loss takes scene 1's best sample (2: 1 + 4) instead
    let agent = agent_variety_loss(&fake, &gt, &scenes)?.to_scalar::<f32>()?;
    assert!((agent - 2.5).abs() < 1e-6, "{agent}");
    let scene = variety_loss(&fake, &gt, None, &scenes)?.to_scalar::<f32>()?;
    assert!((scene - 3.25).abs() < 1e-6, "{scene}");
    Ok(())
}

fn mean_std(t: &Tensor) -> TestResult<(f32, f32, f32)> {
    let v = t.flatten_all()?.to_vec1::<f32>()?;
    let n = v.len() as f32;
    let mean = v.iter().sum::<f32>() / n;
    let std = (v.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / n).sqrt();
    let max_abs = v.iter().fold(0f32, |m, x| m.max(x.abs()));
    Ok((mean, std, max_abs))
}

/// Training init: Kaiming-normal Linear weights, U(±1/√fan_in) biases, U(±1/√h) LSTM parameters.
#[test]
fn init_statistics() -> TestResult {
    let dev = Device::Cpu;
    let varmap = VarMap::new();
    let g = Generator::new(
        &SganConfig::neurosym(),
        VarBuilder::from_varmap(&varmap, DType::F32, &dev),
    )?;
    assert_eq!(g.config().pooling, neurosym_nets::sgan::Pooling::NeuroSym);

    let w = var(&varmap, "pool_net_g.mlp_pre_pool.0.weight")?;
    assert_eq!(w.dims(), &[512, 160]);
    let (mean, std, _) = mean_std(&w)?;
    let want = (2.0f32 / 160.0).sqrt();
    assert!(
        (std - want).abs() < 0.1 * want,
        "kaiming std {std} vs {want}"
    );
    assert!(mean.abs() < 0.05 * want);

    let b = var(&varmap, "pool_net_g.mlp_pre_pool.0.bias")?;
    let (_, std, max_abs) = mean_std(&b)?;
    let bound = 1.0 / 160f32.sqrt();
    assert!(max_abs <= bound);
    assert!(
        (std - bound / 3f32.sqrt()).abs() < 0.15 * bound / 3f32.sqrt(),
        "bias std {std}"
    );

    let bound = 1.0 / 32f32.sqrt();
    for name in ["weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0"] {
        for block in ["encoder.encoder", "decoder.decoder"] {
            let t = var(&varmap, &format!("{block}.{name}"))?;
            let (_, std, max_abs) = mean_std(&t)?;
            assert!(max_abs <= bound, "{block}.{name}: {max_abs} > {bound}");
            assert!(
                (std - bound / 3f32.sqrt()).abs() < 0.15 * bound / 3f32.sqrt(),
                "{block}.{name}: std {std}"
            );
        }
    }
    let phi = var(&varmap, "pool_net_g.spatial_embedding.weight")?;
    assert_eq!(phi.dims(), &[16, 2]);
    assert_eq!(
        var(&varmap, "pool_net_g.mlp_pre_pool.2.weight")?.dims(),
        &[8, 512]
    );
    assert_eq!(
        var(&varmap, "mlp_decoder_context.0.weight")?.dims(),
        &[64, 40]
    );
    Ok(())
}

#[test]
fn config_roundtrip_and_validation() -> TestResult {
    let cfg = SganConfig::neurosym().with_pred_len(8);
    let json = serde_json::to_string(&cfg)?;
    assert!(json.contains("\"pooling\":\"neurosym\""));
    let back: SganConfig = serde_json::from_str(&json)?;
    assert_eq!(back, cfg);
    let partial: SganConfig = serde_json::from_str(r#"{"pred_len": 8, "pooling": "none"}"#)?;
    assert_eq!(partial, SganConfig::sgan_20v_20().with_pred_len(8));
    let bad = SganConfig {
        noise_dim: 0,
        ..SganConfig::default()
    };
    assert!(bad.validate().is_err());
    let args = serde_json::json!({"pooling_type": "pool_net", "pool_every_timestep": true});
    assert!(SganConfig::from_sgan_args(&args).is_err());
    Ok(())
}

/// The fused f32 LSTM pointwise op equals the plain-candle reference cell, in values and gradients,
/// including saturated gates.
#[test]
fn lstm_fused_cell_matches_reference() -> TestResult {
    let dev = Device::Cpu;
    let (in_dim, h_dim, m) = (3, 5, 11);
    let varmap = VarMap::new();
    let lstm = Lstm::new(
        in_dim,
        h_dim,
        VarBuilder::from_varmap(&varmap, DType::F32, &dev),
    )?;
    common::reseed(&varmap, 21)?;
    let cell = lstm.cell()?;
    let mut rng = Rng::new(22);
    // wide input range: saturated sigmoids/tanhs and the exp clamp are exercised too
    let x = Var::from_tensor(&rng.uniform_tensor(&[in_dim, m], -6.0, 6.0)?)?;
    let xg_big = rng.uniform_tensor(&[4 * h_dim, m], -200.0, 200.0)?;
    let h = Var::from_tensor(&rng.normal_tensor(&[h_dim, m], 1.0)?)?;
    let c = Var::from_tensor(&rng.normal_tensor(&[h_dim, m], 2.0)?)?;
    let r_h = rng.normal_tensor(&[h_dim, m], 1.0)?;
    let r_c = rng.normal_tensor(&[h_dim, m], 1.0)?;

    let run = |fused: bool| -> TestResult<Vec<Tensor>> {
        // (in, m) -> (4h, m)
        let xg = cell.input_gates_fm(x.as_tensor())?;
        let (h1, c1) = if fused {
            cell.step(&xg, h.as_tensor(), c.as_tensor())?
        } else {
            cell.step_reference(&xg, h.as_tensor(), c.as_tensor())?
        };
        // a second step, so gradients also flow through h' and c' as inputs
        let (h2, c2) = if fused {
            cell.step(&xg, &h1, &c1)?
        } else {
            cell.step_reference(&xg, &h1, &c1)?
        };
        let loss = ((&h2 * &r_h)?.sum_all()? + (&c2 * &r_c)?.sum_all()?)?;
        let grads = loss.backward()?;
        let mut out = vec![h1, c1, h2, c2];
        for v in [&x, &h, &c] {
            out.push(grads.get(v.as_tensor()).ok_or("missing gradient")?.clone());
        }
        for v in varmap.all_vars() {
            out.push(
                grads
                    .get(v.as_tensor())
                    .ok_or("missing parameter gradient")?
                    .clone(),
            );
        }
        Ok(out)
    };
    let (fused, reference) = (run(true)?, run(false)?);
    assert_eq!(fused.len(), reference.len());
    for (k, (a, b)) in fused.iter().zip(&reference).enumerate() {
        let d = max_abs_diff(a, b)?;
        let scale = b.abs()?.flatten_all()?.max(0)?.to_scalar::<f32>()?.max(1.0);
        assert!(
            d <= 2e-6 * scale,
            "tensor {k}: fused vs reference differ by {d} (scale {scale})"
        );
    }
    // saturated inputs stay finite and in range
    let (h1, c1) = cell.step(&xg_big, h.as_tensor(), c.as_tensor())?;
    let (h1r, c1r) = cell.step_reference(&xg_big, h.as_tensor(), c.as_tensor())?;
    assert!(max_abs_diff(&h1, &h1r)? <= 1e-6 && max_abs_diff(&c1, &c1r)? <= 1e-5);
    assert!(
        h1.flatten_all()?
            .to_vec1::<f32>()?
            .iter()
            .all(|v| v.is_finite() && v.abs() <= 1.0)
    );
    Ok(())
}
