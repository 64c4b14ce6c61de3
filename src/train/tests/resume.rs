//! A training run stopped or killed at any moment and resumed with `--resume` ends with the same
//! model as an uninterrupted run (same tensors, bit for bit).

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::{TestResult, eval_json, run_ok, tensors};

/// The tiny run every case shares: 12 iterations of NeuroSyM-SGAN on 24 zara1 windows.
fn train_cmd(out: &Path) -> Command {
    common::train_cmd(
        &[
            "sgan",
            "--arch",
            "neurosym-sgan",
            "--dataset",
            "zara1",
            "--pred-len",
            "8",
            "--iterations",
            "12",
            "--batch-size",
            "4",
            "--best-k",
            "3",
            "--max-windows",
            "24",
            "--val-every",
            "4",
            "--checkpoint-every",
            "2",
            "--final-eval",
            "none",
            "--quiet",
            "--seed",
            "7",
            "--qtc-threshold",
            "0.01",
        ],
        out,
    )
}

/// Resumes the run writing `resumed` and checks its tensors equal those of `uninterrupted`.
fn resume_and_compare(resumed: &Path, uninterrupted: &Path) -> TestResult {
    let mut c = train_cmd(resumed);
    c.arg("--resume");
    run_ok(c)?;
    assert_eq!(
        tensors(uninterrupted)?,
        tensors(resumed)?,
        "resumed model differs from the uninterrupted one"
    );
    Ok(())
}

#[test]
fn stopped_then_resumed_run_equals_uninterrupted_run() -> TestResult {
    let dir = tempfile::tempdir()?;
    let a = dir.path().join("a.safetensors");
    run_ok(train_cmd(&a))?;

    let b = dir.path().join("b.safetensors");
    let out = train_cmd(&b).arg("--stop-after").arg("6").output()?;
    assert!(!out.status.success(), "--stop-after must end the run early");
    assert!(!b.exists(), "no model file before the run completes");
    // Resuming without --resume is refused rather than silently restarting.
    let out = train_cmd(&b).output()?;
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"));
    resume_and_compare(&b, &a)
}

#[test]
fn killed_then_resumed_run_equals_uninterrupted_run() -> TestResult {
    let dir = tempfile::tempdir()?;
    let a = dir.path().join("a.safetensors");
    run_ok(train_cmd(&a))?;

    let b = dir.path().join("b.safetensors");
    let ckpt = dir.path().join("b.safetensors.run/checkpoint.safetensors");
    let mut child = train_cmd(&b).spawn()?;
    // Kill (SIGKILL) as soon as a first checkpoint exists: mid-run, at no chosen point.
    let start = Instant::now();
    while !ckpt.exists() && start.elapsed() < Duration::from_secs(120) {
        if child.try_wait()?.is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().ok();
    child.wait()?;
    resume_and_compare(&b, &a)
}

#[test]
fn model_file_has_a_manifest_and_evaluates() -> TestResult {
    let dir = tempfile::tempdir()?;
    let a = dir.path().join("m.safetensors");
    run_ok(train_cmd(&a))?;
    let file = neurosym_nets::model_file::read_model_file(&a)?;
    let m = &file.manifest;
    assert_eq!(m.architecture.name(), "neurosym-sgan");
    assert_eq!((m.obs_len, m.pred_len), (8, 8));
    let qtc = m.qtc.ok_or("no qtc settings")?;
    assert_eq!(qtc.config.threshold, 0.01);
    let training = m.training.as_ref().ok_or("no training info")?;
    assert_eq!(
        (training.iterations, training.seed, training.batch_size),
        (12, 7, 4)
    );
    assert!(
        file.tensors
            .contains_key("pool_net_g.mlp_pre_pool.0.weight")
    );
    let report = eval_json(
        &["--dataset", "zara1", "--pred-len", "8", "--samples", "2"],
        &a,
    )?;
    let ade = report["scenes"]["zara1"]["ade"].as_f64().ok_or("no ade")?;
    assert!(ade.is_finite() && ade > 0.0);
    Ok(())
}

/// The CV-residual recipe's state survives a stop: the augmentation draws and the best validated
/// generator (`--keep best-val`, kept in the checkpoint as `best.*`) resume exactly, so the model
/// file (the best state, not the last) equals an uninterrupted run's.
#[test]
fn recipe_run_with_best_val_resumes_exactly() -> TestResult {
    let recipe = |out: &Path| {
        let mut c = train_cmd(out);
        c.args([
            "--decoding",
            "cv-residual",
            "--augment",
            "--keep",
            "best-val",
            "--g-lr",
            "1e-3",
        ]);
        c.args(["--eval-samples", "3"]);
        c
    };
    let dir = tempfile::tempdir()?;
    let a = dir.path().join("a.safetensors");
    run_ok(recipe(&a))?;
    let b = dir.path().join("b.safetensors");
    let out = recipe(&b).args(["--stop-after", "6"]).output()?;
    assert!(!out.status.success(), "--stop-after must end the run early");
    let mut c = recipe(&b);
    c.arg("--resume");
    run_ok(c)?;
    assert_eq!(tensors(&a)?, tensors(&b)?, "resumed recipe model differs");
    let log = std::fs::read_to_string(dir.path().join("a.safetensors.run/train.log"))?;
    assert!(log.contains("\"ade_k\""), "best-val validations are logged");
    Ok(())
}
