//! A DA-RNN training run stopped after a checkpoint and resumed with `--resume` ends with the same
//! model tensors as an uninterrupted run; the model file loads and `eval --dataset jrdb-cafe` reads it.

mod common;

use std::path::Path;
use std::process::Command;

use common::{TestResult, eval_json, run_ok, tensors};

fn train_cmd(out: &Path) -> Command {
    common::train_cmd(
        &[
            "darnn",
            "--arch",
            "neurosym-darnn",
            "--dataset",
            "jrdb-cafe",
            "--pred-len",
            "8",
            "--iterations",
            "10",
            "--hidden",
            "12",
            "--max-windows",
            "30",
            "--val-every",
            "4",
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
    )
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
