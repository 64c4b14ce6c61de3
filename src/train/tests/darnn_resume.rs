//! A DA-RNN training run stopped after a checkpoint and resumed with `--resume` ends with the same
//! model tensors as an uninterrupted run (also with early stopping, whose file holds the best
//! validation's weights); the model file loads and `eval --dataset jrdb-cafe` reads it; the paper's
//! `--targets absolute` stays available.

mod common;

use std::path::Path;
use std::process::Command;

use common::{TestResult, eval_json, run_ok, tensors};

fn train_cmd(out: &Path) -> Command {
    train_cmd_with(&["--iterations", "10", "--val-every", "4"], out)
}

fn train_cmd_with(extra: &[&str], out: &Path) -> Command {
    let mut c = common::train_cmd(
        &[
            "darnn",
            "--arch",
            "neurosym-darnn",
            "--dataset",
            "jrdb-cafe",
            "--pred-len",
            "8",
            "--hidden",
            "12",
            "--max-windows",
            "30",
            "--checkpoint-every",
            "3",
            "--quiet",
            "--seed",
            "5",
            "--qtc-threshold",
            "0.02",
            "--decay-every",
            "4",
            "--lr-decay",
            "0.5",
        ],
        out,
    );
    c.args(extra);
    c
}

/// The manifest of a model file.
fn manifest(path: &Path) -> Result<serde_json::Value, Box<dyn std::error::Error>> {
    let file = neurosym_nets::model_file::read_model_file(path)?;
    Ok(serde_json::to_value(&file.manifest)?)
}

#[test]
fn early_stopping_keeps_the_best_validation_and_resumes() -> TestResult {
    let dir = tempfile::tempdir()?;
    // lr 0.05 over 30 windows: the val RMSE soon stops falling.
    let flags = [
        "--patience",
        "2",
        "--val-every",
        "1",
        "--iterations",
        "40",
        "--lr",
        "0.05",
        "--targets",
        "displacement",
    ];
    let full = dir.path().join("full.safetensors");
    run_ok(train_cmd_with(&flags, &full))?;
    let resumed = dir.path().join("resumed.safetensors");
    let mut c = train_cmd_with(&flags, &resumed);
    c.args(["--stop-after", "3"]);
    assert!(!c.output()?.status.success());
    let mut c = train_cmd_with(&flags, &resumed);
    c.arg("--resume");
    run_ok(c)?;
    assert_eq!(tensors(&full)?, tensors(&resumed)?);
    let m = manifest(&full)?;
    let training = &m["training"];
    assert!(
        training["iterations"].as_u64().is_some_and(|i| i < 40),
        "did not stop early: {training}"
    );
    // The file's val RMSE is the lowest of the history, and not the last one's.
    let history = training["recipe"]["val_history"]
        .as_array()
        .ok_or("no history")?;
    let rmse: Vec<f64> = history
        .iter()
        .filter_map(|r| r["val"]["rmse"].as_f64())
        .collect();
    let best = rmse.iter().copied().fold(f64::INFINITY, f64::min);
    let final_val = training["recipe"]["final_val"]["rmse"]
        .as_f64()
        .ok_or("no final val")?;
    assert_eq!(final_val, best);
    assert_ne!(rmse.last().copied(), Some(best));
    assert_eq!(m["config"]["encoding"]["kind"], "displacement");
    Ok(())
}

#[test]
fn the_papers_absolute_targets_stay_available() -> TestResult {
    let dir = tempfile::tempdir()?;
    let out = dir.path().join("abs.safetensors");
    let flags = [
        "--iterations",
        "4",
        "--val-every",
        "2",
        "--targets",
        "absolute",
    ];
    run_ok(train_cmd_with(&flags, &out))?;
    let m = manifest(&out)?;
    assert_eq!(m["config"]["encoding"]["kind"], "absolute");
    let report = eval_json(&["--dataset", "jrdb-cafe", "--pred-len", "8"], &out)?;
    assert!(report["val"]["rmse"].as_f64().is_some_and(f64::is_finite));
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
    c.args(["--resume", "--clip", "1.0"]);
    let out = c.output()?;
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("other arguments"));
    // eval reads the model file.
    let report = eval_json(&["--dataset", "jrdb-cafe", "--pred-len", "8"], &full)?;
    assert_eq!(report["architecture"], "neurosym-darnn");
    assert!(
        report["test"]["rmse"]
            .as_f64()
            .is_some_and(|v| v.is_finite() && v > 0.0)
    );
    Ok(())
}
