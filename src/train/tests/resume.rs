//! A training run stopped or killed at any moment and resumed with `--resume` ends with the same
//! model as an uninterrupted run (same tensors, bit for bit).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn data_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/datasets")
}

/// The tiny run every case shares: 12 iterations of NeuroSyM-SGAN on 24 zara1 windows.
fn train_cmd(out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_neurosym-train"));
    c.args([
        "train",
        "--arch",
        "neurosym-sgan",
        "--dataset",
        "zara1",
        "--pred-len",
        "8",
    ])
    .args([
        "--iterations",
        "12",
        "--batch-size",
        "4",
        "--best-k",
        "3",
        "--max-windows",
        "24",
    ])
    .args([
        "--val-every",
        "4",
        "--checkpoint-every",
        "2",
        "--final-eval",
        "none",
        "--quiet",
        "--seed",
        "7",
    ])
    .arg("--qtc-threshold")
    .arg("0.01")
    .arg("--out")
    .arg(out)
    .arg("--data-root")
    .arg(data_root())
    .env("RAYON_NUM_THREADS", "1")
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    c
}

fn tensors(path: &Path) -> Result<HashMap<String, Vec<u8>>, Box<dyn std::error::Error>> {
    let bytes = std::fs::read(path)?;
    let st = safetensors::SafeTensors::deserialize(&bytes)?;
    Ok(st
        .tensors()
        .into_iter()
        .map(|(n, v)| (n, v.data().to_vec()))
        .collect())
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

fn run_ok(mut c: Command) -> TestResult {
    let out = c.output()?;
    assert!(
        out.status.success(),
        "training failed: {}",
        String::from_utf8_lossy(&out.stderr)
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
    let out = Command::new(env!("CARGO_BIN_EXE_neurosym-train"))
        .args([
            "eval",
            "--dataset",
            "zara1",
            "--pred-len",
            "8",
            "--samples",
            "2",
            "--format",
            "json",
            "--model",
        ])
        .arg(&a)
        .arg("--data-root")
        .arg(data_root())
        .env("RAYON_NUM_THREADS", "1")
        .output()?;
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    let ade = report["scenes"]["zara1"]["ade"].as_f64().ok_or("no ade")?;
    assert!(ade.is_finite() && ade > 0.0);
    Ok(())
}
