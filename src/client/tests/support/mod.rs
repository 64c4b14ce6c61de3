//! Test support: in-process `neurosym-server`s on free loopback ports (multicast scouting off),
//! clients and fake replicas connected only to them, the `neurosym` binary, bounded waits.
//!
//! Every wait is bounded by [`WAIT`]; a test that would hang fails instead.

// Each test binary uses a different part of this module.
#![allow(dead_code, clippy::unwrap_used)]

use std::future::IntoFuture;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow, bail};
use neurosym_client::{Client, ClientOptions};
use neurosym_server::ServeConfig;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

/// Upper bound of any single wait in a test.
pub const WAIT: Duration = Duration::from_secs(20);

/// Awaits `fut`, failing after [`WAIT`].
pub async fn within<T>(what: &str, fut: impl IntoFuture<Output = T>) -> anyhow::Result<T> {
    tokio::time::timeout(WAIT, fut.into_future())
        .await
        .map_err(|_| anyhow!("timed out after {WAIT:?}: {what}"))
}

/// Polls `check` every 20 ms until it is true, for at most [`WAIT`].
pub async fn eventually(what: &str, mut check: impl FnMut() -> bool) -> anyhow::Result<()> {
    within(what, async {
        while !check() {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })
    .await
}

/// A loopback endpoint on a port that was free a moment ago.
pub fn free_endpoint() -> anyhow::Result<String> {
    let listener = std::net::TcpListener::bind("127.0.0.1:0")?;
    Ok(format!("tcp/127.0.0.1:{}", listener.local_addr()?.port()))
}

fn port_of(endpoint: &str) -> anyhow::Result<u16> {
    endpoint
        .rsplit(':')
        .next()
        .and_then(|p| p.parse().ok())
        .ok_or_else(|| anyhow!("no port in {endpoint}"))
}

/// A peer configuration that listens on `listen` and connects to `connect`, nothing else.
pub fn peer_config(listen: &[&str], connect: &[&str]) -> anyhow::Result<zenoh::Config> {
    let mut c = zenoh::Config::default();
    let mut set = |k: &str, v: String| c.insert_json5(k, &v).map_err(|e| anyhow!("{k}: {e}"));
    set("mode", "\"peer\"".into())?;
    set("scouting/multicast/enabled", "false".into())?;
    set("scouting/gossip/enabled", "false".into())?;
    set("listen/endpoints", serde_json::json!(listen).to_string())?;
    set("connect/endpoints", serde_json::json!(connect).to_string())?;
    Ok(c)
}

/// Installs a `RUST_LOG`-filtered log subscriber once (quiet by default).
pub fn init_logs() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn,zenoh=error"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_test_writer()
        .try_init();
}

/// A running in-process server (built-in `cv` only, an empty models folder).
pub struct TestServer {
    /// Where it listens, `tcp/127.0.0.1:<port>`.
    pub endpoint: String,
    shutdown: Option<oneshot::Sender<()>>,
    handle: Option<JoinHandle<anyhow::Result<()>>>,
    _models: tempfile::TempDir,
}

/// Starts `neurosym_server::run` on a free loopback port; returns once the port is bound.
pub async fn start_server() -> anyhow::Result<TestServer> {
    start_server_on(&free_endpoint()?).await
}

/// Starts `neurosym_server::run` listening on `endpoint` (`tcp/127.0.0.1:<port>`); returns
/// once the port is bound.
pub async fn start_server_on(endpoint: &str) -> anyhow::Result<TestServer> {
    init_logs();
    let endpoint = endpoint.to_string();
    let models = tempfile::tempdir()?;
    let cfg = ServeConfig {
        models_dir: models.path().to_path_buf(),
        poll_interval_ms: 200,
        workers: 2,
        ..ServeConfig::default()
    };
    let port = port_of(&endpoint)?;
    let (tx, rx) = oneshot::channel::<()>();
    let handle = tokio::spawn(neurosym_server::run(
        cfg,
        peer_config(&[&endpoint], &[])?,
        async {
            let _ = rx.await;
        },
    ));
    within("the server to listen", async {
        while tokio::net::TcpStream::connect(("127.0.0.1", port))
            .await
            .is_err()
        {
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    })
    .await?;
    Ok(TestServer {
        endpoint,
        shutdown: Some(tx),
        handle: Some(handle),
        _models: models,
    })
}

impl TestServer {
    /// Stops the server (drain, undeclare, close) and waits for it.
    pub async fn stop(mut self) -> anyhow::Result<()> {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        if let Some(handle) = self.handle.take() {
            within("the server to stop", handle).await???;
        }
        Ok(())
    }
}

impl Drop for TestServer {
    fn drop(&mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
    }
}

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
