//! Python programs in the tests (the independent ROS 2 client of `tests/ros2/`): making their
//! pinned packages importable, and running them to completion.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use anyhow::{Context, bail};

/// The interpreter.
pub const PYTHON: &str = "python3";

/// The repository root.
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs `python3 args` from the repository root to completion (the scripts bound their own run
/// time), capturing both pipes.
pub async fn python(args: Vec<String>) -> anyhow::Result<Output> {
    tokio::task::spawn_blocking(move || {
        Command::new(PYTHON)
            .args(&args)
            .current_dir(repo_root())
            .stdin(Stdio::null())
            .output()
            .with_context(|| format!("running {PYTHON} (is Python 3 installed?)"))
    })
    .await?
}

/// Makes `import <modules>` work, installing `requirements` (relative to the repository root)
/// with `pip install --user` when it fails; an error says why when that is impossible, so a
/// test never passes without having run its client.
pub async fn ensure_modules(modules: &str, requirements: &str) -> anyhow::Result<()> {
    let import = format!("import {modules}");
    let check = || python(vec!["-c".into(), import.clone()]);
    if check().await?.status.success() {
        return Ok(());
    }
    let args = [
        "-m",
        "pip",
        "install",
        "--user",
        "--quiet",
        "-r",
        requirements,
    ];
    let install = python(args.iter().map(|s| s.to_string()).collect()).await?;
    if !install.status.success() {
        bail!(
            "`{import}` fails and `{PYTHON} -m pip install --user -r {requirements}` failed (no \
             network?); install them first. pip said:\n{}",
            String::from_utf8_lossy(&install.stderr)
        );
    }
    let after = check().await?;
    if !after.status.success() {
        bail!(
            "{requirements} installed but `{import}` still fails:\n{}",
            String::from_utf8_lossy(&after.stderr)
        );
    }
    Ok(())
}
