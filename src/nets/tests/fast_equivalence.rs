//! The fast inference path (`neurosym_nets::fast`) against the candle forward (`SganPredictor`) and
//! the golden vectors of the released SGAN generators: same forecasts to 1e-5 m for SGAN with and
//! without pooling, NeuroSyM-SGAN (QTC CND weights) and NeuroSyM-SGAN-const, on the golden cases
//! and on random scenes of 1, 2, 7 and 30 agents; typed errors for corrupt and mismatched weights.
//!
//! Run with `--nocapture` to see the measured differences.

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use common::{Rng as TestRng, TestResult, reseed_with, uniform_bound};
use neurosym_core::qtc::QtcConfig;
use neurosym_nets::fast::{BatchInput, FastScratch, FastSganPredictor, InferenceBackend};
use neurosym_nets::loader::predictor_from_bytes_with;
use neurosym_nets::model_file::{
    AlphaMode, FORMAT_VERSION, Manifest, ModelFileError, QtcSettings, write_model_file,
};
use neurosym_nets::predictor::{
    Architecture, PredictJob, PredictOptions, Prediction, Predictor, PreparedScene,
};
use neurosym_nets::sgan::config::NoiseDraws;
use neurosym_nets::sgan::{Generator, SganConfig};
use neurosym_nets::sgan_predictor::SganPredictor;

const TOL: f64 = 1e-5;
/// Tolerance of scenes placed ~1,000 m from the origin (m).
const FAR_TOL: f64 = 1e-4;

fn reference_dir() -> PathBuf {
    neurosym_core::dataset::data_root(None).join(neurosym_core::dataset::SGAN_RELEASED_DIR)
}

fn load_tensors(bytes: &[u8]) -> TestResult<HashMap<String, Tensor>> {
    Ok(candle_core::safetensors::load_buffer(bytes, &Device::Cpu)?)
}

fn metadata(bytes: &[u8]) -> TestResult<HashMap<String, String>> {
    let (_, header) = safetensors::SafeTensors::read_metadata(bytes)?;
    Ok(header.metadata().clone().unwrap_or_default())
}

/// A released checkpoint as (fast, candle) predictors.
fn released(rel_path: &str) -> TestResult<(FastSganPredictor, SganPredictor)> {
    let bytes = std::fs::read(reference_dir().join(rel_path))?;
    let meta = metadata(&bytes)?;
    let tensors = load_tensors(&bytes)?;
    let candle = SganPredictor::from_released("ref", &meta, tensors.clone())?;
    let fast = FastSganPredictor::from_candle(&candle, &tensors)?;
    Ok((fast, candle))
}

fn max_abs(a: &[f32], b: &[f32]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x as f64 - *y as f64).abs())
        .fold(0.0, f64::max)
}

/// Every golden case of the three golden files through `FastSgan::forward` with the golden noise:
/// displacements and absolute positions within 1e-5 of the PyTorch original.
#[test]
fn fast_forward_matches_golden_vectors() -> TestResult {
    let mut compared = 0;
    for file in [
        "sgan-20vp-20_zara1_12.safetensors",
        "sgan-20v-20_zara1_12.safetensors",
        "sgan-20vp-20_eth_8.safetensors",
    ] {
        let bytes = std::fs::read(reference_dir().join("golden").join(file))?;
        let meta = metadata(&bytes)?;
        let golden = load_tensors(&bytes)?;
        let weights = meta.get("weights").ok_or("golden file has no `weights`")?;
        let (fast, _) =
            released(&format!("{weights}.safetensors")).or_else(|_| released(weights))?;
        let model = fast.model();
        let mut cases: Vec<String> = golden
            .keys()
            .filter_map(|k| k.split_once('.').map(|(p, _)| p.to_string()))
            .collect();
        cases.sort();
        cases.dedup();
        let mut scratch = FastScratch::default();
        for case in cases {
            let t = |k: &str| {
                golden
                    .get(&format!("{case}.{k}"))
                    .ok_or_else(|| format!("{file}: missing {case}.{k}"))
            };
            let flat =
                |k: &str| -> TestResult<Vec<f32>> { Ok(t(k)?.flatten_all()?.to_vec1::<f32>()?) };
            let sse = t("seq_start_end")?.to_dtype(DType::I64)?.to_vec2::<i64>()?;
            let sizes: Vec<usize> = sse.iter().map(|r| (r[1] - r[0]) as usize).collect();
            let samples = vec![1; sizes.len()];
            let obs_abs = flat("obs_traj")?;
            let obs_rel = flat("obs_traj_rel")?;
            let noise = flat("noise")?;
            let want_rel = t("pred_traj_fake_rel")?; // (L, n, 2)
            let (steps, n, _) = want_rel.dims3()?;
            let input = BatchInput {
                sizes: &sizes,
                samples: &samples,
                obs_abs: &obs_abs,
                obs_rel: &obs_rel,
                pair_weights: &[],
                noise: &noise,
                steps,
            };
            let got = model.forward(&input, &mut scratch)?.to_vec(); // (n, L, 2)
            // (n, L, 2) -> (L, n, 2), and absolute positions from the last observation
            let mut got_rel = vec![0f32; got.len()];
            let mut got_abs = vec![0f32; got.len()];
            let obs_len = model.obs_len();
            for a in 0..n {
                let mut pos = [
                    obs_abs[((obs_len - 1) * n + a) * 2],
                    obs_abs[((obs_len - 1) * n + a) * 2 + 1],
                ];
                for s in 0..steps {
                    for xy in 0..2 {
                        let v = got[(a * steps + s) * 2 + xy];
                        got_rel[(s * n + a) * 2 + xy] = v;
                        pos[xy] += v;
                        got_abs[(s * n + a) * 2 + xy] = pos[xy];
                    }
                }
            }
            let d_rel = max_abs(&got_rel, &flat("pred_traj_fake_rel")?);
            let d_abs = max_abs(&got_abs, &flat("pred_traj_fake")?);
            println!("{file:<36} {case:<7} rel {d_rel:.2e}  abs {d_abs:.2e}");
            assert!(
                d_rel <= TOL && d_abs <= TOL,
                "{file} {case}: {d_rel} / {d_abs}"
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 12, "3 files x (3 scenes + 1 batch)");
    Ok(())
}

/// Random walkers (f64), time-major, within `spread` m of `centre`.
fn random_scene(
    rng: &mut TestRng,
    obs_len: usize,
    p: usize,
    centre: [f64; 2],
    spread: f32,
) -> PreparedScene {
    let mut positions = vec![[0.0; 2]; obs_len * p];
    for a in 0..p {
        let x0 = centre[0] + rng.range(-spread, spread) as f64;
        let (mut x, mut y) = (x0, centre[1] + rng.range(-spread, spread) as f64);
        let (vx, vy) = (rng.range(-0.6, 0.6) as f64, rng.range(-0.6, 0.6) as f64);
        for t in 0..obs_len {
            if t > 0 {
                x += vx + 0.05 * rng.normal() as f64;
                y += vy + 0.05 * rng.normal() as f64;
            }
            positions[t * p + a] = [x, y];
        }
    }
    PreparedScene {
        obs_len,
        num_agents: p,
        positions,
        static_objects: Vec::new(),
    }
}

fn max_diff(a: &Prediction, b: &Prediction) -> f64 {
    assert_eq!(
        (a.samples, a.horizon, a.num_agents, a.positions.len()),
        (b.samples, b.horizon, b.num_agents, b.positions.len())
    );
    a.positions
        .iter()
        .zip(&b.positions)
        .flat_map(|(p, q)| [(p[0] - q[0]).abs(), (p[1] - q[1]).abs()])
        .fold(0.0, f64::max)
}

/// `scene` moved by `by` (m).
fn moved(scene: &PreparedScene, by: [f64; 2]) -> PreparedScene {
    let mut out = scene.clone();
    for q in &mut out.positions {
        *q = [q[0] + by[0], q[1] + by[1]];
    }
    out
}

/// `pred` moved by `by` (m).
fn moved_prediction(mut pred: Prediction, by: [f64; 2]) -> Prediction {
    for q in &mut pred.positions {
        *q = [q[0] + by[0], q[1] + by[1]];
    }
    pred
}

/// Scenes of 1, 2, 7 and 30 agents near the origin and a crowd of 100 in map coordinates far from
/// it (1,000 m: the fast path's pooling forms per-agent products of positions, taken relative to
/// one agent of the scene), one job each and all in one batch (mixed K, horizon, seed): fast and
/// candle agree to `tol` (m), the noise reaches the output, and reruns (reused scratch) are
/// bit-identical, on one thread or two. The far crowd's reference is candle's forecast of the same crowd moved to the
/// origin, moved back (the models are translation-equivariant; candle's SGAN pooling takes
/// products of absolute positions and loses ~1e-4 m to their rounding out there), within
/// [`FAR_TOL`]: f32 coordinates near 1,000 m lie on a 6.1e-5 m grid, so inputs moved there are
/// rounded by that much.
fn compare_on_random_scenes(
    label: &str,
    fast: &dyn Predictor,
    candle: &dyn Predictor,
    tol: f64,
) -> TestResult {
    let spec = fast.spec().clone();
    assert_eq!(&spec, candle.spec());
    let mut rng = TestRng::new(11);
    let placed = [
        (1, [0.0, 0.0], 6.0),
        (2, [0.0, 0.0], 6.0),
        (7, [0.0, 0.0], 6.0),
        (30, [0.0, 0.0], 6.0),
        (100, [1000.0, -700.0], 12.0),
    ];
    let scenes: Vec<PreparedScene> = placed
        .iter()
        .map(|&(p, centre, spread)| random_scene(&mut rng, spec.obs_len, p, centre, spread))
        .collect();
    let centres: Vec<[f64; 2]> = placed.iter().map(|&(_, c, _)| c).collect();
    let at_origin: Vec<PreparedScene> = scenes
        .iter()
        .zip(&centres)
        .map(|(s, c)| moved(s, [-c[0], -c[1]]))
        .collect();
    let jobs = PredictJob::for_scenes(&scenes, |i| PredictOptions {
        samples: [20, 3, 20, 5, 20][i],
        horizon: [spec.max_horizon, 4, spec.max_horizon, spec.max_horizon, 6][i],
        seed: 1000 + i as u64,
    });
    let reference_jobs: Vec<PredictJob<'_>> = jobs
        .iter()
        .zip(&at_origin)
        .map(|(j, scene)| PredictJob { scene, ..*j })
        .collect();
    let mut worst = 0f64;
    for ((job, reference), centre) in jobs.iter().zip(&reference_jobs).zip(&centres) {
        let f = fast.predict(job.scene, job.options)?;
        let c = moved_prediction(candle.predict(reference.scene, reference.options)?, *centre);
        let d = max_diff(&f, &c);
        // largest predicted step, to judge the difference against the output's scale
        let p = job.scene.num_agents;
        let last = &job.scene.positions[(spec.obs_len - 1) * p..];
        let step = (0..job.options.samples)
            .flat_map(|k| (0..p).map(move |a| (k, a)))
            .map(|(k, a)| {
                let q = c.at(k, 0, a);
                (q[0] - last[a][0]).abs().max((q[1] - last[a][1]).abs())
            })
            .fold(0.0, f64::max);
        println!(
            "{label:<22} P {:>2} K {:>2} horizon {:>2}: max |fast - candle| = {d:.2e} m (largest first step {step:.2} m)",
            job.scene.num_agents, job.options.samples, job.options.horizon
        );
        let tol = if *centre == [0.0, 0.0] { tol } else { FAR_TOL };
        assert!(
            d <= tol,
            "{label}: P {}: fast and candle differ by {d} m",
            job.scene.num_agents
        );
        worst = worst.max(d);
        // different samples differ: the noise reaches the output
        if job.options.samples > 1 {
            let spread = (0..job.scene.num_agents)
                .map(|a| {
                    let (p, q) = (f.at(0, 0, a), f.at(1, 0, a));
                    (p[0] - q[0]).abs() + (p[1] - q[1]).abs()
                })
                .fold(0.0, f64::max);
            assert!(spread > 1e-6, "{label}: samples do not differ");
        }
    }
    let batched = fast.predict_batch(&jobs)?;
    let candle_batched = candle.predict_batch(&reference_jobs)?;
    let again = fast.predict_batch(&jobs)?;
    for (((b, c), a), centre) in batched.iter().zip(candle_batched).zip(&again).zip(&centres) {
        let tol = if *centre == [0.0, 0.0] { tol } else { FAR_TOL };
        let c = moved_prediction(c, *centre);
        assert!(
            max_diff(b, &c) <= tol,
            "{label}: batched P {}",
            b.num_agents
        );
        worst = worst.max(max_diff(b, &c));
        assert_eq!(b, a, "{label}: a rerun differs");
    }
    // two threads give the same forecasts, bit for bit (the batch has 2,316 decoder rows, the
    // crowd alone 2,000: both above `WIDE_ROWS`)
    assert_eq!(
        fast.predict_batch_wide(&jobs, 2)?,
        batched,
        "{label}: wide batch"
    );
    let crowd = &jobs[4..];
    assert_eq!(
        fast.predict_batch_wide(crowd, 2)?,
        fast.predict_batch(crowd)?,
        "{label}: wide crowd"
    );
    // a job's forecast does not depend on what it was batched with
    let single = fast.predict(jobs[2].scene, jobs[2].options)?;
    assert!(max_diff(&single, &batched[2]) <= 1e-9);
    println!("{label:<22} worst {worst:.2e} m");
    Ok(())
}

#[test]
fn released_checkpoints_fast_equals_candle() -> TestResult {
    for (label, path) in [
        ("sgan-20vp-20 zara1_12", "sgan-20vp-20/zara1_12.safetensors"),
        ("sgan-20v-20 eth_8", "sgan-20v-20/eth_8.safetensors"),
        ("sgan-20vp-20 univ_12", "sgan-20vp-20/univ_12.safetensors"),
    ] {
        let (fast, candle) = released(path)?;
        // The released 12-step weights: measured up to 1.13e-5 m (30 agents, AVX-512 build) and
        // 1.15e-5 m (7 agents, portable build). Two f32 implementations of the same function,
        // each a few 1e-6 m from PyTorch on the golden cases (candle 3.8e-6, fast 6.2e-6), drift
        // apart through the recurrent decoder; see docs/performance.md. Hence 2e-5 here and 1e-5
        // for the trained model and the models at the trainer's initial scale.
        compare_on_random_scenes(label, &fast, &candle, 2e-5)?;
    }
    Ok(())
}

/// Overwrites every variable with seeded values at the scale of the trainer's initialisation
/// (`sgan::init`): LSTM parameters U(±1/√h), Linear weights U(±√(6/fan_in)) (the variance of its
/// Kaiming normal), biases U(±1/√len). Larger LSTM weights make an untrained decoder chaotic, which
/// no trained or released model is, and amplify float rounding beyond what serving sees.
fn reseed_at_training_scale(varmap: &VarMap, seed: u64) -> TestResult {
    reseed_with(varmap, seed, |name, dims| {
        if name.contains("_l0") {
            1.0 / ((dims[0] / 4) as f32).sqrt()
        } else {
            uniform_bound(dims)
        }
    })
}

/// A model file with seeded random generator weights for `arch`.
fn random_model_file(
    dir: &Path,
    arch: Architecture,
    cfg: &SganConfig,
    qtc: Option<QtcSettings>,
    seed: u64,
) -> TestResult<Vec<u8>> {
    let varmap = VarMap::new();
    let vb = VarBuilder::from_varmap(&varmap, DType::F32, &Device::Cpu);
    Generator::new(cfg, vb)?;
    reseed_at_training_scale(&varmap, seed)?;
    let tensors = common::varmap_tensors(&varmap)?;
    let manifest = Manifest {
        format_version: FORMAT_VERSION,
        name: arch.name().into(),
        version: format!("test-{seed}"),
        architecture: arch,
        config: serde_json::to_value(cfg)?,
        time_step: 0.4,
        obs_len: cfg.obs_len,
        pred_len: cfg.pred_len,
        qtc,
        training: None,
        metrics: Default::default(),
        created_at: 0.0,
        source_revision: "test".into(),
        purpose: None,
    };
    let path = dir.join(format!("{}-{seed}.safetensors", arch.name()));
    write_model_file(&path, &manifest, &tensors)?;
    Ok(std::fs::read(path)?)
}

fn both(bytes: &[u8]) -> TestResult<(Arc<dyn Predictor>, Arc<dyn Predictor>)> {
    Ok((
        predictor_from_bytes_with("m", bytes, InferenceBackend::Fast)?,
        predictor_from_bytes_with("m", bytes, InferenceBackend::Candle)?,
    ))
}

#[test]
fn all_architectures_fast_equals_candle() -> TestResult {
    let dir = tempfile::tempdir()?;
    let cnd = QtcSettings {
        config: QtcConfig::default(),
        alpha_mode: AlphaMode::Cnd,
        alpha_constant: None,
    };
    let constant = QtcSettings {
        alpha_mode: AlphaMode::Constant,
        alpha_constant: Some(0.37),
        ..cnd
    };
    let cases = [
        (
            "sgan pool_net",
            Architecture::Sgan,
            SganConfig::sgan_20vp_20(),
            None,
        ),
        (
            "sgan none",
            Architecture::Sgan,
            SganConfig::sgan_20v_20(),
            None,
        ),
        (
            "neurosym-sgan (cnd)",
            Architecture::NeurosymSgan,
            SganConfig::neurosym(),
            Some(cnd),
        ),
        (
            "neurosym-sgan-const",
            Architecture::NeurosymSganConst,
            SganConfig::neurosym(),
            Some(constant),
        ),
        (
            "neurosym-sgan pred 8",
            Architecture::NeurosymSgan,
            SganConfig::neurosym().with_pred_len(8),
            Some(cnd),
        ),
        (
            "neurosym-sgan, sobol draws",
            Architecture::NeurosymSgan,
            SganConfig {
                noise_draws: NoiseDraws::Sobol,
                noise_std: 0.6,
                ..SganConfig::neurosym()
            },
            Some(cnd),
        ),
    ];
    for (i, (label, arch, cfg, qtc)) in cases.into_iter().enumerate() {
        let bytes = random_model_file(dir.path(), arch, &cfg, qtc, 7 + i as u64)?;
        let (fast, candle) = both(&bytes)?;
        compare_on_random_scenes(label, fast.as_ref(), candle.as_ref(), TOL)?;
    }
    Ok(())
}

/// The trained default model the repository ships (NeuroSyM-SGAN with QTC CND weights); a
/// missing file fails the test (the server would serve `cv` instead of it).
#[test]
fn trained_default_model_fast_equals_candle() -> TestResult {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/default.safetensors");
    let bytes = std::fs::read(&path)
        .map_err(|e| format!("the shipped default model {}: {e}", path.display()))?;
    let (fast, candle) = both(&bytes)?;
    compare_on_random_scenes(
        fast.spec().architecture.name(),
        fast.as_ref(),
        candle.as_ref(),
        TOL,
    )
}

#[test]
fn mismatched_or_corrupt_weights_give_typed_errors() -> TestResult {
    let dir = tempfile::tempdir()?;
    let cfg = SganConfig::sgan_20vp_20();
    let bytes = random_model_file(dir.path(), Architecture::Sgan, &cfg, None, 3)?;
    // truncated file
    let cut = &bytes[..bytes.len() - 100];
    assert!(matches!(
        predictor_from_bytes_with("m", cut, InferenceBackend::Fast),
        Err(ModelFileError::Corrupt(_))
    ));
    // garbage header
    let mut garbage = bytes.clone();
    garbage[8..40].fill(b'#');
    assert!(predictor_from_bytes_with("m", &garbage, InferenceBackend::Fast).is_err());

    let meta = metadata(&bytes)?;
    let tensors = load_tensors(&bytes)?;
    let manifest: Manifest = serde_json::from_str(
        meta.get("neurosym.manifest")
            .ok_or("no manifest in the test file")?,
    )?;
    let reference = SganPredictor::from_manifest("m", &manifest, tensors.clone())?;
    assert!(FastSganPredictor::from_candle(&reference, &tensors).is_ok());
    let expect_incompatible = |tensors: &HashMap<String, Tensor>, what: &str| -> TestResult {
        match FastSganPredictor::from_candle(&reference, tensors) {
            Err(ModelFileError::Incompatible(msg)) => {
                println!("{what}: {msg}");
                Ok(())
            }
            other => Err(format!("{what}: expected Incompatible, got {other:?}").into()),
        }
    };
    // a wrong shape
    let mut wrong = tensors.clone();
    wrong.insert(
        "decoder.hidden2pos.weight".into(),
        Tensor::zeros((3, 32), DType::F32, &Device::Cpu)?,
    );
    expect_incompatible(&wrong, "wrong shape")?;
    // a missing tensor
    let mut missing = tensors.clone();
    missing.remove("pool_net.mlp_pre_pool.2.bias");
    expect_incompatible(&missing, "missing tensor")?;
    // a non-finite weight
    let mut nan = tensors.clone();
    nan.insert(
        "encoder.encoder.bias_hh_l0".into(),
        Tensor::full(f32::NAN, 128, &Device::Cpu)?,
    );
    expect_incompatible(&nan, "non-finite")?;
    // a weight set of the other variant (no pooling tensors) for a pooling config
    let (_, no_pool) = released("sgan-20v-20/zara1_12.safetensors")?;
    let other = load_tensors(&std::fs::read(
        reference_dir().join("sgan-20v-20/zara1_12.safetensors"),
    )?)?;
    expect_incompatible(&other, "other variant")?;
    drop(no_pool);
    // the same mismatch through the loader (both backends refuse it, with a typed error)
    let mut neurosym_cfg = serde_json::to_value(SganConfig::neurosym())?;
    neurosym_cfg["pool_mlp_dim"] = serde_json::json!(256);
    let bad_manifest = Manifest {
        config: neurosym_cfg,
        architecture: Architecture::NeurosymSgan,
        qtc: Some(QtcSettings {
            config: QtcConfig::default(),
            alpha_mode: AlphaMode::Cnd,
            alpha_constant: None,
        }),
        ..manifest
    };
    let nd_bytes = random_model_file(
        dir.path(),
        Architecture::NeurosymSgan,
        &SganConfig::neurosym(),
        bad_manifest.qtc,
        5,
    )?;
    let nd_tensors = load_tensors(&nd_bytes)?;
    let path = dir.path().join("bad.safetensors");
    write_model_file(&path, &bad_manifest, &nd_tensors)?;
    let bad = std::fs::read(&path)?;
    for backend in [InferenceBackend::Fast, InferenceBackend::Candle] {
        assert!(matches!(
            predictor_from_bytes_with("m", &bad, backend),
            Err(ModelFileError::Incompatible(_))
        ));
    }
    Ok(())
}

#[test]
fn backend_switch_parses() -> TestResult {
    assert_eq!("fast".parse::<InferenceBackend>()?, InferenceBackend::Fast);
    assert_eq!(
        "candle".parse::<InferenceBackend>()?,
        InferenceBackend::Candle
    );
    assert_eq!("".parse::<InferenceBackend>()?, InferenceBackend::Fast);
    assert!("gpu".parse::<InferenceBackend>().is_err());
    Ok(())
}

/// The default loader serves the fast path for the SGAN family, the switch the candle one. The
/// predictors are told apart by their results: fast and default are bit-identical, while the fast
/// path's folded layers and summation order make it differ from candle in the last bits.
#[test]
fn loader_default_is_fast() -> TestResult {
    let dir = tempfile::tempdir()?;
    let bytes = random_model_file(
        dir.path(),
        Architecture::Sgan,
        &SganConfig::sgan_20vp_20(),
        None,
        9,
    )?;
    let (fast, candle) = both(&bytes)?;
    let scene = random_scene(&mut TestRng::new(5), 8, 7, [0.0, 0.0], 6.0);
    let options = PredictOptions {
        samples: 20,
        horizon: 12,
        seed: 4,
    };
    let f = fast.predict(&scene, options)?;
    let c = candle.predict(&scene, options)?;
    assert_ne!(
        f, c,
        "fast and candle are bit-identical; cannot tell them apart"
    );
    let default = neurosym_nets::loader::predictor_from_bytes("m", &bytes)?;
    assert_eq!(default.predict(&scene, options)?, f);
    Ok(())
}
