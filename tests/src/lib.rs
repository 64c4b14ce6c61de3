//! Test helpers for the end-to-end suite: start a real `neurosym-server` on a loopback port with
//! multicast scouting off, talk to it through a zenoh client session, build scenes.
//!
//! Every wait is bounded ([`WAIT`], through [`within`]); a test that hangs fails instead.
//! Each server listens on its own free `tcp/127.0.0.1` port and its client connects only
//! there, so tests running in parallel never see each other.

use std::future::{Future, IntoFuture};
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, anyhow, bail};
use neurosym_proto::{
    AgentTrack, Codec, DecodeLimits, ErrorReply, Forecast, Health, Horizon, ModelList, Snapshot,
    StampedPoint, Stats, keys,
};
use neurosym_server::ServeConfig;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;
use zenoh::query::ConsolidationMode;

/// Upper bound of any single wait in a test.
pub const WAIT: Duration = Duration::from_secs(20);

/// Poll interval of the models folder in tests.
pub const POLL: Duration = Duration::from_millis(50);

/// Awaits `fut`, failing after [`WAIT`].
pub async fn within<T>(what: &str, fut: impl IntoFuture<Output = T>) -> anyhow::Result<T> {
    tokio::time::timeout(WAIT, fut.into_future())
        .await
        .map_err(|_| anyhow!("timed out after {WAIT:?}: {what}"))
}

/// Polls `check` every 20 ms until it returns `Some`, for at most [`WAIT`].
pub async fn eventually<T, F, Fut>(what: &str, mut check: F) -> anyhow::Result<T>
where
    F: FnMut() -> Fut,
    Fut: Future<Output = anyhow::Result<Option<T>>>,
{
    within(what, async {
        loop {
            if let Some(value) = check().await? {
                return Ok(value);
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    })
    .await?
}

/// A released SGAN-20VP-20 checkpoint (ZARA1, pred 12) from the shared reference folder.
pub fn sgan_pooling_file() -> PathBuf {
    reference("sgan-20vp-20/zara1_12.safetensors")
}

/// A released SGAN-20V-20 checkpoint (ZARA1, pred 12): same shapes of input, another version.
pub fn sgan_plain_file() -> PathBuf {
    reference("sgan-20v-20/zara1_12.safetensors")
}

fn reference(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/reference/sgan-released")
        .join(name)
}

/// Writes `bytes` as `dir/<name>.safetensors` the way the trainer does: a `.tmp` file, then a
/// rename, so the server never sees half a file.
pub fn install_model(dir: &Path, name: &str, bytes: &[u8]) -> anyhow::Result<()> {
    // The trainer's own writer: `<name>.safetensors.tmp`, fsync, rename.
    let target = dir.join(format!("{name}.safetensors"));
    neurosym_nets::model_file::write_atomically(&target, bytes)
        .with_context(|| format!("writing {}", target.display()))
}

/// Copies a reference checkpoint into `dir` as `<name>.safetensors`.
pub fn install_reference(dir: &Path, name: &str, file: &Path) -> anyhow::Result<()> {
    let bytes = std::fs::read(file).with_context(|| format!("reading {}", file.display()))?;
    install_model(dir, name, &bytes)
}

/// The test configuration: `dir` as models folder, 50 ms polls, 2 workers, defaults otherwise.
pub fn test_config(dir: &Path) -> ServeConfig {
    ServeConfig {
        models_dir: dir.to_path_buf(),
        poll_interval_ms: POLL.as_millis() as u64,
        workers: 2,
        ..ServeConfig::default()
    }
}

fn free_port() -> anyhow::Result<u16> {
    let listener = std::net::TcpListener::bind("127.0.0.1:0")?;
    Ok(listener.local_addr()?.port())
}

fn loopback_config(listen: Option<&str>, connect: Option<&str>) -> anyhow::Result<zenoh::Config> {
    let mut c = zenoh::Config::default();
    let set = |c: &mut zenoh::Config, k: &str, v: String| {
        c.insert_json5(k, &v).map_err(|e| anyhow!("{k}: {e}"))
    };
    set(&mut c, "mode", "\"peer\"".into())?;
    set(&mut c, "scouting/multicast/enabled", "false".into())?;
    set(
        &mut c,
        "listen/endpoints",
        serde_json::json!(listen.into_iter().collect::<Vec<_>>()).to_string(),
    )?;
    set(
        &mut c,
        "connect/endpoints",
        serde_json::json!(connect.into_iter().collect::<Vec<_>>()).to_string(),
    )?;
    Ok(c)
}

/// A running server and a client session connected to it.
pub struct TestServer {
    /// The server's endpoint, `tcp/127.0.0.1:<port>`.
    pub endpoint: String,
    /// A client session connected to the server only.
    pub client: zenoh::Session,
    /// The server's zenoh id.
    pub zid: String,
    shutdown: Option<oneshot::Sender<()>>,
    handle: Option<JoinHandle<anyhow::Result<()>>>,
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

/// Starts `neurosym_server::run(cfg, ..)` on a free loopback port and returns once it answers.
pub async fn start_server(cfg: ServeConfig) -> anyhow::Result<TestServer> {
    init_logs();
    let port = free_port()?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let server_config = loopback_config(Some(&endpoint), None)?;
    let (tx, rx) = oneshot::channel::<()>();
    let handle = tokio::spawn(neurosym_server::run(cfg, server_config, async {
        let _ = rx.await;
    }));
    // Wait until the port is bound, then connect a client there.
    within("the server to listen", async {
        while tokio::net::TcpStream::connect(("127.0.0.1", port))
            .await
            .is_err()
        {
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    })
    .await?;
    let client = within(
        "the client session to open",
        zenoh::open(loopback_config(None, Some(&endpoint))?),
    )
    .await?
    .map_err(|e| anyhow!("opening the client session: {e}"))?;
    let mut server = TestServer {
        endpoint,
        client,
        zid: String::new(),
        shutdown: Some(tx),
        handle: Some(handle),
    };
    // The stats queryable is declared last: once it answers, every queryable is known here.
    let zid = eventually("the server's queryables", || async {
        let replies = server
            .get(
                keys::STATS_ANY,
                Vec::new(),
                "application/json",
                Duration::from_millis(500),
            )
            .await?;
        Ok(replies
            .into_iter()
            .next()
            .and_then(|r| r.ok().map(|(bytes, _)| bytes))
            .and_then(|bytes| {
                serde_json::from_slice::<serde_json::Value>(&bytes)
                    .ok()?
                    .get("zid")?
                    .as_str()
                    .map(str::to_owned)
            }))
    })
    .await?;
    server.zid = zid;
    Ok(server)
}

/// One reply: `Ok((payload, encoding))` or `Err((payload, encoding))` for `reply_err`.
pub type RawReply = Result<(Vec<u8>, String), (Vec<u8>, String)>;

impl TestServer {
    /// Sends a query and collects every reply until zenoh says the query is complete.
    pub async fn get(
        &self,
        key: &str,
        payload: Vec<u8>,
        encoding: &str,
        timeout: Duration,
    ) -> anyhow::Result<Vec<RawReply>> {
        let replies = self
            .client
            .get(key)
            .payload(payload)
            .encoding(encoding)
            .consolidation(ConsolidationMode::None)
            .timeout(timeout)
            .await
            .map_err(|e| anyhow!("get {key}: {e}"))?;
        within(&format!("replies to {key}"), async {
            let mut out = Vec::new();
            while let Ok(reply) = replies.recv_async().await {
                out.push(match reply.result() {
                    Ok(sample) => Ok((
                        sample.payload().to_bytes().into_owned(),
                        sample.encoding().to_string(),
                    )),
                    Err(err) => Err((
                        err.payload().to_bytes().into_owned(),
                        err.encoding().to_string(),
                    )),
                });
            }
            out
        })
        .await
    }

    /// Sends raw bytes to a predict key and returns its only reply (fails unless exactly one).
    pub async fn predict_raw(
        &self,
        key: &str,
        payload: Vec<u8>,
        encoding: &str,
    ) -> anyhow::Result<RawReply> {
        let mut replies = self
            .get(key, payload, encoding, Duration::from_secs(15))
            .await?;
        if replies.len() != 1 {
            bail!("{key}: expected exactly one reply, got {}", replies.len());
        }
        Ok(replies.remove(0))
    }

    /// Sends `snapshot` to model `model` in `codec`; the reply must come back in `codec`.
    pub async fn predict(
        &self,
        model: &str,
        snapshot: &Snapshot,
        codec: Codec,
    ) -> anyhow::Result<Result<Forecast, ErrorReply>> {
        self.predict_on(&keys::predict(model), snapshot, codec)
            .await
    }

    /// Like [`TestServer::predict`], on any predict key (e.g. a replica key).
    pub async fn predict_on(
        &self,
        key: &str,
        snapshot: &Snapshot,
        codec: Codec,
    ) -> anyhow::Result<Result<Forecast, ErrorReply>> {
        let reply = self
            .predict_raw(key, codec.encode(snapshot)?, codec.encoding())
            .await?;
        decode_reply(reply, codec)
    }

    /// The model list.
    pub async fn models(&self) -> anyhow::Result<ModelList> {
        self.control(keys::MODELS).await
    }

    /// This server's health.
    pub async fn health(&self) -> anyhow::Result<Health> {
        self.control(keys::HEALTH).await
    }

    /// This server's stats, as JSON (with the server's extension fields).
    pub async fn stats_json(&self) -> anyhow::Result<serde_json::Value> {
        self.control(&keys::stats(&self.zid)).await
    }

    /// This server's stats.
    pub async fn stats(&self) -> anyhow::Result<Stats> {
        Ok(serde_json::from_value(self.stats_json().await?)?)
    }

    async fn control<T: serde::de::DeserializeOwned>(&self, key: &str) -> anyhow::Result<T> {
        match self
            .predict_raw(key, Vec::new(), "application/json")
            .await?
        {
            Ok((bytes, encoding)) => {
                if encoding != "application/json" {
                    bail!("{key} answered in {encoding}");
                }
                Ok(serde_json::from_slice(&bytes)?)
            }
            Err((bytes, _)) => bail!(
                "{key} answered an error: {}",
                String::from_utf8_lossy(&bytes)
            ),
        }
    }

    /// Asks the server to shut down (without waiting).
    pub fn trigger_shutdown(&mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
    }

    /// Shuts the server down, waits for `run` to return, closes the client.
    pub async fn stop(mut self) -> anyhow::Result<()> {
        self.trigger_shutdown();
        if let Some(handle) = self.handle.take() {
            within("the server to stop", handle)
                .await??
                .context("the server's run() failed")?;
        }
        within("the client to close", self.client.close())
            .await?
            .map_err(|e| anyhow!("closing the client: {e}"))?;
        Ok(())
    }
}

/// Decodes a predict reply in `codec`, checking the reply's encoding.
pub fn decode_reply(reply: RawReply, codec: Codec) -> anyhow::Result<Result<Forecast, ErrorReply>> {
    let limits = DecodeLimits::new(64 << 20);
    match reply {
        Ok((bytes, encoding)) => {
            if encoding != codec.encoding() {
                bail!(
                    "forecast came back in {encoding}, expected {}",
                    codec.encoding()
                );
            }
            Ok(Ok(codec.decode(&bytes, &limits)?))
        }
        Err((bytes, encoding)) => {
            if encoding != codec.encoding() {
                bail!(
                    "error reply came back in {encoding}, expected {}",
                    codec.encoding()
                );
            }
            Ok(Err(codec.decode(&bytes, &limits)?))
        }
    }
}

/// An agent walking at `(vx, vy)` m/s, observed every `dt` s at `points` points ending at `stamp`.
pub fn walker(
    id: &str,
    start: [f64; 2],
    velocity: [f64; 2],
    points: usize,
    dt: f64,
    stamp: f64,
) -> AgentTrack {
    let history = (0..points)
        .map(|i| {
            let back = (points - 1 - i) as f64 * dt;
            let t = stamp - back;
            let elapsed = i as f64 * dt;
            StampedPoint {
                t,
                x: start[0] + velocity[0] * elapsed,
                y: start[1] + velocity[1] * elapsed,
            }
        })
        .collect();
    AgentTrack {
        id: id.to_string(),
        kind: Default::default(),
        history,
    }
}

/// A snapshot of `n` agents walking side by side, 8 points at 0.4 s ending at `stamp` 10.0.
pub fn crowd(request_id: &str, n: usize) -> Snapshot {
    let agents = (0..n)
        .map(|i| {
            let y = i as f64 * 0.8;
            let vx = if i % 2 == 0 { 1.2 } else { -1.0 };
            walker(
                &format!("p{i}"),
                [if vx > 0.0 { 0.0 } else { 8.0 }, y],
                [vx, 0.1],
                8,
                0.4,
                10.0,
            )
        })
        .collect();
    Snapshot::new(request_id, 10.0, "map", agents)
}

/// `crowd` with explicit samples, seed and horizon.
pub fn crowd_with(
    request_id: &str,
    n: usize,
    samples: u32,
    seed: Option<u64>,
    horizon: Option<Horizon>,
) -> Snapshot {
    let mut s = crowd(request_id, n);
    s.options.samples = Some(samples);
    s.options.seed = seed;
    s.options.horizon = horizon;
    s
}
