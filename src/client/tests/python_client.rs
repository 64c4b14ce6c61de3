//! The Python planner client (`examples/python/planner_client.py`, eclipse-zenoh from PyPI)
//! against the real server, in process, over loopback.
//!
//! The test installs the pinned package (`examples/python/requirements.txt`) with
//! `pip install --user` when `import zenoh` fails; if that is impossible (no network, no pip)
//! it fails with a message saying so, rather than passing without having run the client.

#![allow(clippy::unwrap_used)]

mod support;

use std::process::Output;

use anyhow::{Context, bail};
use support::{repo_root, run_command, start_cv_server};

const PYTHON: &str = "python3";

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The `eclipse-zenoh==X` line of the example's requirements.
fn pinned_requirement() -> anyhow::Result<String> {
    let path = repo_root().join("examples/python/requirements.txt");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    text.lines()
        .map(str::trim)
        .find(|l| l.starts_with("eclipse-zenoh=="))
        .map(str::to_owned)
        .with_context(|| format!("no eclipse-zenoh== pin in {}", path.display()))
}

async fn python(args: &[&str]) -> anyhow::Result<Output> {
    run_command(PYTHON, args.iter().map(|s| s.to_string()).collect())
        .await
        .with_context(|| format!("running {PYTHON} (is Python 3 installed?)"))
}

/// Makes `import zenoh` work, installing the pinned release if needed.
async fn ensure_zenoh_module() -> anyhow::Result<()> {
    if python(&["-c", "import zenoh"]).await?.status.success() {
        return Ok(());
    }
    let requirement = pinned_requirement()?;
    let install = python(&["-m", "pip", "install", "--user", "--quiet", &requirement]).await?;
    if !install.status.success() {
        bail!(
            "the Python zenoh module is missing and `{PYTHON} -m pip install --user {requirement}` \
             failed (no network?); install it first. pip said:\n{}",
            text(&install.stderr)
        );
    }
    let check = python(&["-c", "import zenoh"]).await?;
    if !check.status.success() {
        bail!(
            "{requirement} installed but `import zenoh` still fails:\n{}",
            text(&check.stderr)
        );
    }
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn python_client_gets_a_forecast_from_the_server() -> anyhow::Result<()> {
    ensure_zenoh_module().await?;
    let server = start_cv_server().await?;
    let script = repo_root().join("examples/python/planner_client.py");
    let script = script.to_string_lossy().into_owned();
    let connect = ["--connect", &server.endpoint, "--no-multicast-scouting"];
    let mut args = vec![
        script.as_str(),
        "--scene",
        "examples/scene-crossing.json",
        "--model",
        "cv",
        "--format",
        "json",
    ];
    args.extend(connect);
    let out = python(&args).await?;
    assert!(
        out.status.success(),
        "planner_client failed:\n{}",
        text(&out.stderr)
    );
    let forecast: serde_json::Value = serde_json::from_slice(&out.stdout)
        .with_context(|| format!("not JSON:\n{}", text(&out.stdout)))?;
    assert_eq!(forecast["request_id"], "crossing-1");
    assert_eq!(forecast["model"]["name"], "cv");
    let agents = forecast["agents"].as_array().unwrap();
    assert_eq!(agents.len(), 4);
    for agent in agents {
        let samples = agent["samples"].as_array().unwrap();
        assert_eq!(samples.len(), 20);
        assert!(
            samples
                .iter()
                .all(|s| s.as_array().map(Vec::len) == Some(12))
        );
    }
    // The default summary format, and a server error reply as exit code 1.
    let mut args = vec![script.as_str(), "--scene", "examples/scene-cafe.json"];
    args.extend(connect);
    let out = python(&args).await?;
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("customer-leaving: 20 samples"),
        "{}",
        text(&out.stdout)
    );
    let mut args = vec![script.as_str(), "--model", "nosuch"];
    args.extend(connect);
    let out = python(&args).await?;
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("unknown_model"),
        "{}",
        text(&out.stderr)
    );
    server.stop().await
}
