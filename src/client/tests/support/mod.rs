//! Client-test support on top of the shared harness [`neurosym_testkit`] (in-process servers on
//! free loopback ports, bounded waits): clients connected only to them, the `neurosym` binary.
//!
//! Every wait is bounded by [`WAIT`]; a test that would hang fails instead.

// Each test binary uses a different part of this module.
#![allow(dead_code, unused_imports, clippy::unwrap_used)]

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use neurosym_client::{Client, ClientOptions};
pub use neurosym_testkit::{
    WAIT, eventually, free_endpoint, init_logs, peer_config, reconnecting_config, start_cv_server,
    start_cv_server_on, within,
};

/// A client connected only to `endpoints`, that has discovered `replicas` replicas.
pub async fn client_for(
    endpoints: &[&str],
    opts: ClientOptions,
    replicas: usize,
) -> anyhow::Result<Client> {
    let client = within(
        "the client session to open",
        Client::connect(peer_config(&[], endpoints)?, opts),
    )
    .await??;
    let found = client.wait_for_replicas(replicas, WAIT).await;
    if found < replicas {
        bail!("discovered {found} of {replicas} replicas");
    }
    Ok(client)
}

/// A session listening on `endpoint` only, connected to nothing (a fake replica's).
pub async fn listening_session(endpoint: &str) -> anyhow::Result<zenoh::Session> {
    within(
        "the fake's session",
        zenoh::open(peer_config(&[endpoint], &[])?),
    )
    .await?
    .map_err(|e| anyhow::anyhow!("{e}"))
}

/// The repository root (for `examples/`).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The zenoh flags that make the CLI reach `endpoint` only.
pub fn zenoh_flags(endpoint: &str) -> Vec<String> {
    vec![
        "-e".into(),
        endpoint.into(),
        "--no-multicast-scouting".into(),
        "--cfg".into(),
        "scouting/gossip/enabled:false".into(),
    ]
}

/// Runs `program args` to completion in a blocking task, killing it after [`WAIT`].
pub async fn run_command(program: impl AsRef<Path>, args: Vec<String>) -> anyhow::Result<Output> {
    let program = program.as_ref().to_path_buf();
    let what = format!("{} {}", program.display(), args.join(" "));
    tokio::task::spawn_blocking(move || -> anyhow::Result<Output> {
        let mut child = Command::new(&program)
            .args(&args)
            .current_dir(repo_root())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .with_context(|| format!("starting {}", program.display()))?;
        // Read both pipes while the child runs, so that a large output cannot block it.
        let drain = |pipe: Option<Box<dyn std::io::Read + Send>>| {
            std::thread::spawn(move || {
                let mut bytes = Vec::new();
                if let Some(mut pipe) = pipe {
                    let _ = pipe.read_to_end(&mut bytes);
                }
                bytes
            })
        };
        let stdout = drain(child.stdout.take().map(|p| Box::new(p) as _));
        let stderr = drain(child.stderr.take().map(|p| Box::new(p) as _));
        let deadline = Instant::now() + WAIT;
        let status = loop {
            if let Some(status) = child.try_wait()? {
                break status;
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                let _ = child.wait();
                bail!("{} ran past {WAIT:?}", program.display());
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        Ok(Output {
            status,
            stdout: stdout.join().unwrap_or_default(),
            stderr: stderr.join().unwrap_or_default(),
        })
    })
    .await
    .with_context(|| format!("running {what}"))?
}

/// Runs the `neurosym` binary of this crate.
pub async fn neurosym(args: &[&str]) -> anyhow::Result<Output> {
    run_command(
        env!("CARGO_BIN_EXE_neurosym"),
        args.iter().map(|s| s.to_string()).collect(),
    )
    .await
}
