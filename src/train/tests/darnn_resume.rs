//! A DA-RNN training run stopped after a checkpoint and resumed with `--resume` ends with the same
//! model tensors as an uninterrupted run; the model file loads and `eval --dataset jrdb-cafe` reads it.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

type TestResult = Result<(), Box<dyn std::error::Error>>;

fn data_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/datasets")
}

fn train_cmd(out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_neurosym-train"));
    c.args([
        "train",
        "--arch",
        "neurosym-darnn",
        "--dataset",
        "jrdb-cafe",
        "--pred-len",
        "8",
    ])
    .args([
        "--iterations",
        "10",
        "--darnn-hidden",
        "12",
        "--max-windows",
        "30",
    ])
    .args([
        "--val-every",
        "4",
        "--checkpoint-every",
        "3",
        "--quiet",
        "--seed",
        "5",
    ])
    .args([
        "--qtc-threshold",
        "0.02",
        "--darnn-decay-every",
        "4",
        "--darnn-lr-decay",
        "0.5",
    ])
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

fn run_ok(mut c: Command) -> TestResult {
    let out = c.output()?;
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(())
}

#[test]
fn stopped_and_resumed_equals_uninterrupted() -> TestResult {
    let dir = tempfile::tempdir()?;
    let full = dir.path().join("full.safetensors");
    run_ok(train_cmd(&full))?;
    let resumed = dir.path().join("resumed.safetensors");
    let mut c = train_cmd(&resumed);
    c.args(["--stop-after", "6"]);
    let out = c.output()?;
    assert!(!out.status.success(), "--stop-after should stop the run");
    assert!(!resumed.exists());
    // Without --resume the existing checkpoint is refused.
    let out = train_cmd(&resumed).output()?;
    assert!(!out.status.success());
    let mut c = train_cmd(&resumed);
    c.arg("--resume");
    run_ok(c)?;
    let (a, b) = (tensors(&full)?, tensors(&resumed)?);
    assert!(a.contains_key("enc.attn.w_e.weight") && a.contains_key("dec.head.v.bias"));
    assert_eq!(a, b, "resumed model differs from the uninterrupted one");
    // A changed argument is refused on resume.
    let other = dir.path().join("other.safetensors");
    let mut c = train_cmd(&other);
    c.args(["--stop-after", "3"]);
    let _ = c.output()?;
    let mut c = train_cmd(&other);
    c.args(["--resume", "--darnn-clip", "1.0"]);
    let out = c.output()?;
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("other arguments"));
    // eval reads the model file.
    let out = Command::new(env!("CARGO_BIN_EXE_neurosym-train"))
        .args([
            "eval",
            "--dataset",
            "jrdb-cafe",
            "--pred-len",
            "8",
            "--format",
            "json",
            "--model",
        ])
        .arg(&full)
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
    assert_eq!(report["architecture"], "neurosym-darnn");
    assert!(
        report["test"]["rmse"]
            .as_f64()
            .is_some_and(|v| v.is_finite() && v > 0.0)
    );
    Ok(())
}
