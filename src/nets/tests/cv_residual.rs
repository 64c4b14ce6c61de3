//! The CV-residual decoding: a generator whose `hidden2pos` is zero (the trainer's start,
//! `sgan::init::zero_residual_head`) predicts exactly constant velocity, through both serving
//! paths; a standing agent stays put; and the residual is turned into each agent's heading frame.
//! With speed-gated noise a standing agent gets one forecast in all samples, also with the shipped
//! default model.

mod common;

use candle_core::{DType, Device};
use candle_nn::{VarBuilder, VarMap};
use common::{TestResult, reseed};
use neurosym_nets::fast::{FastSganPredictor, InferenceBackend};
use neurosym_nets::loader::predictor_from_bytes_with;
use neurosym_nets::predictor::{
    Architecture, ModelSpec, PredictJob, PredictOptions, Predictor, PreparedScene,
};
use neurosym_nets::sgan::config::{Decoding, cv_residual};
use neurosym_nets::sgan::init::zero_residual_head;
use neurosym_nets::sgan::{Generator, SganConfig};
use neurosym_nets::sgan_predictor::SganPredictor;

fn scene() -> PreparedScene {
    // agent 0 walks diagonally, agent 1 stands, agent 2 curves
    let mut positions = Vec::new();
    for t in 0..8 {
        let t = t as f64;
        positions.push([0.3 * t, 0.2 * t]);
        positions.push([4.0, -1.0]);
        positions.push([-2.0 + 0.4 * t, 3.0 + 0.02 * t * t]);
    }
    PreparedScene {
        obs_len: 8,
        num_agents: 3,
        positions,
        static_objects: Vec::new(),
    }
}

/// A 12-step query of `sc` with `samples` samples and noise seed `seed`.
fn job(sc: &PreparedScene, samples: usize, seed: u64) -> PredictJob<'_> {
    PredictJob {
        scene: sc,
        options: PredictOptions {
            samples,
            horizon: 12,
            seed,
        },
    }
}

fn predictors(cfg: &SganConfig) -> TestResult<(SganPredictor, FastSganPredictor)> {
    let vars = VarMap::new();
    Generator::new(
        cfg,
        VarBuilder::from_varmap(&vars, DType::F32, &Device::Cpu),
    )?;
    reseed(&vars, 5)?;
    zero_residual_head(&vars, cfg)?;
    let tensors = common::varmap_tensors(&vars)?;
    let spec = ModelSpec {
        name: "residual".into(),
        version: "test".into(),
        architecture: Architecture::Sgan,
        obs_len: 8,
        pred_len: cfg.pred_len,
        max_horizon: cfg.pred_len,
        time_step: 0.4,
        qtc: None,
        uses_static_objects: false,
    };
    let candle = SganPredictor::from_tensors(spec, cfg, None, tensors.clone())?;
    let fast = FastSganPredictor::from_candle(&candle, &tensors)?;
    Ok((candle, fast))
}

#[test]
fn an_untrained_residual_model_is_constant_velocity() -> TestResult {
    let cfg = SganConfig {
        decoding: Decoding::CvResidual,
        ..SganConfig::sgan_20vp_20()
    };
    let (candle, fast) = predictors(&cfg)?;
    let sc = scene();
    let job = job(&sc, 5, 1);
    for p in [&candle as &dyn Predictor, &fast] {
        let out = p.predict_batch(&[job])?.remove(0);
        for k in 0..5 {
            for t in 0..12 {
                for a in 0..3 {
                    let last = sc.positions[7 * 3 + a];
                    let prev = sc.positions[6 * 3 + a];
                    let step = (t + 1) as f64;
                    let want = [
                        last[0] + step * (last[0] - prev[0]),
                        last[1] + step * (last[1] - prev[1]),
                    ];
                    let got = out.positions[(k * 12 + t) * 3 + a];
                    assert!(
                        (got[0] - want[0]).abs() < 1e-5 && (got[1] - want[1]).abs() < 1e-5,
                        "{}: sample {k} step {t} agent {a}: {got:?} vs {want:?}",
                        p.spec().name
                    );
                }
            }
        }
        // the standing agent stays exactly where it stood
        assert!(
            out.positions
                .iter()
                .skip(1)
                .step_by(3)
                .all(|q| *q == [4.0, -1.0])
        );
    }
    Ok(())
}

#[test]
fn the_residual_turns_with_the_heading() {
    // heading along +y: a residual along +x (forward in the heading frame) adds along +y
    let d = cv_residual([0.0, 0.5], [0.1, 0.0]);
    assert!(
        (d[0] - 0.0).abs() < 1e-7 && (d[1] - 0.6).abs() < 1e-7,
        "{d:?}"
    );
    // and a residual along +y (left of the heading) points to −x
    let d = cv_residual([0.0, 0.5], [0.0, 0.1]);
    assert!(
        (d[0] + 0.1).abs() < 1e-7 && (d[1] - 0.5).abs() < 1e-7,
        "{d:?}"
    );
    // no heading below the threshold: the world frame
    assert_eq!(cv_residual([0.0, 0.0], [0.1, 0.2]), [0.1, 0.2]);
}

#[test]
fn a_trained_residual_head_moves_away_from_cv_in_both_paths_alike() -> TestResult {
    // with a non-zero head both paths still agree (the transform is the same function)
    let cfg = SganConfig {
        decoding: Decoding::CvResidual,
        ..SganConfig::sgan_20vp_20()
    };
    let (candle, fast) = trained(&cfg, 6)?;
    let sc = scene();
    let job = job(&sc, 3, 2);
    let a = candle.predict_batch(&[job])?.remove(0);
    let b = fast.predict_batch(&[job])?.remove(0);
    assert_close(&a.positions, &b.positions);
    let moved = a
        .positions
        .iter()
        .skip(1)
        .step_by(3)
        .any(|q| (q[0] - 4.0).abs() > 1e-3);
    assert!(moved, "a random head should move the standing agent");
    Ok(())
}

/// Both serving paths of a generator with SGAN's random init (`hidden2pos` not zeroed).
fn trained(cfg: &SganConfig, seed: u64) -> TestResult<(SganPredictor, FastSganPredictor)> {
    let vars = VarMap::new();
    Generator::new(
        cfg,
        VarBuilder::from_varmap(&vars, DType::F32, &Device::Cpu),
    )?;
    reseed(&vars, seed)?;
    let tensors = common::varmap_tensors(&vars)?;
    let (candle0, _) = predictors(cfg)?;
    let candle = SganPredictor::from_tensors(candle0.spec().clone(), cfg, None, tensors.clone())?;
    let fast = FastSganPredictor::from_candle(&candle, &tensors)?;
    Ok((candle, fast))
}

/// The candle and fast paths' positions agree to 1e-4 m.
fn assert_close(a: &[[f64; 2]], b: &[[f64; 2]]) {
    let max = a
        .iter()
        .zip(b)
        .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
        .fold(0.0, f64::max);
    assert!(max < 1e-4, "candle and fast differ by {max} m");
}

/// Whether agent `a` (of 3) has the same forecast in every sample.
fn one_forecast(positions: &[[f64; 2]], samples: usize, a: usize) -> bool {
    let track = |k: usize| (0..12).map(move |t| positions[(k * 12 + t) * 3 + a]);
    (1..samples).all(|k| track(k).eq(track(0)))
}

#[test]
fn speed_gated_noise_gives_a_standing_agent_one_forecast_in_both_paths() -> TestResult {
    let gated = SganConfig {
        decoding: Decoding::CvResidual,
        noise_gate_speed: 0.2,
        ..SganConfig::sgan_20vp_20()
    };
    let sc = scene();
    let job = job(&sc, 4, 3);
    let (candle, fast) = trained(&gated, 8)?;
    let a = candle.predict_batch(&[job])?.remove(0);
    let b = fast.predict_batch(&[job])?.remove(0);
    assert_close(&a.positions, &b.positions);
    for out in [&a, &b] {
        // agent 1 stands (gate 0); agents 0 and 2 walk faster than 0.2 m per step (gate 1)
        assert!(one_forecast(&out.positions, 4, 1));
        assert!(!one_forecast(&out.positions, 4, 0));
        assert!(!one_forecast(&out.positions, 4, 2));
    }
    // the same weights without the gate spread the standing agent over the samples
    let free = SganConfig {
        noise_gate_speed: 0.0,
        ..gated
    };
    let (candle, fast) = trained(&free, 8)?;
    for p in [&candle as &dyn Predictor, &fast] {
        let out = p.predict_batch(&[job])?.remove(0);
        assert!(!one_forecast(&out.positions, 4, 1), "{}", p.spec().name);
    }
    Ok(())
}

/// Issue 14: the speed-gated model (G = 0.2; shipped as `default-joint`, the default before issue
/// 26) gives a person standing still one forecast in every sample, through both serving paths,
/// and keeps it near where it stood.
#[test]
fn the_gated_model_keeps_a_standing_person_in_place() -> TestResult {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models/default-joint.safetensors");
    let bytes = std::fs::read(&path)?;
    let sc = scene();
    for backend in [InferenceBackend::Fast, InferenceBackend::Candle] {
        let p = predictor_from_bytes_with("default", &bytes, backend)?;
        let out = p.predict_batch(&[job(&sc, 20, 4)])?.remove(0);
        assert!(one_forecast(&out.positions, 20, 1), "{backend:?}");
        let end = out.positions[11 * 3 + 1];
        let moved = (end[0] - 4.0).hypot(end[1] + 1.0);
        assert!(
            moved < 0.5,
            "{backend:?}: the standing agent ends {moved} m away"
        );
        // the walkers keep their spread
        assert!(!one_forecast(&out.positions, 20, 0), "{backend:?}");
    }
    Ok(())
}
