//! What the trainer's end-to-end tests share: the data root, the `neurosym-train` command lines
//! (single-threaded, quiet), running them, and reading a model file's tensors.

// Each test binary compiles this module and uses only part of it.
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The result of a test.
pub type TestResult = Result<(), Box<dyn std::error::Error>>;

/// The repository root (the checkout).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The data root: `NEUROSYM_DATA`, else the checkout's `data/`.
pub fn data_root() -> PathBuf {
    neurosym_core::dataset::data_root(None)
}

/// `neurosym-train train <args> --out <out> --data-root <root>`, single-threaded, stdout dropped,
/// stderr captured.
pub fn train_cmd(args: &[&str], out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_neurosym-train"));
    c.arg("train")
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--data-root")
        .arg(data_root())
        .env("RAYON_NUM_THREADS", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

/// Runs `c` and asserts it succeeded.
pub fn run_ok(mut c: Command) -> TestResult {
    let out = c.output()?;
    assert!(
        out.status.success(),
        "training failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(())
}

/// The tensors of a safetensors file, by name, as raw bytes.
pub fn tensors(path: &Path) -> Result<HashMap<String, Vec<u8>>, Box<dyn std::error::Error>> {
    let bytes = std::fs::read(path)?;
    let st = safetensors::SafeTensors::deserialize(&bytes)?;
    Ok(st
        .tensors()
        .into_iter()
        .map(|(n, v)| (n, v.data().to_vec()))
        .collect())
}

/// `neurosym-train eval <args> --format json --model <model> --data-root <root>`, single-threaded;
/// asserts it succeeded and returns its JSON report.
pub fn eval_json(
    args: &[&str],
    model: &Path,
) -> Result<serde_json::Value, Box<dyn std::error::Error>> {
    let out = Command::new(env!("CARGO_BIN_EXE_neurosym-train"))
        .arg("eval")
        .args(args)
        .args(["--format", "json", "--model"])
        .arg(model)
        .arg("--data-root")
        .arg(data_root())
        .env("RAYON_NUM_THREADS", "1")
        .output()?;
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(serde_json::from_slice(&out.stdout)?)
}
