//! The one test harness of the client tests (`src/client/tests`) and the end-to-end tests
//! (`tests/`): a real `neurosym-server` in-process on a loopback port with multicast scouting and
//! gossip off, a zenoh client session connected only there, and bounded waits.
//!
//! Every wait is bounded ([`WAIT`], through [`within`]); a test that hangs fails instead.
//! Each server listens on its own free `tcp/127.0.0.1` port and its client connects only
//! there, so tests running in parallel never see each other.

// Tests may unwrap; this crate is only built for them.
#![allow(clippy::unwrap_used)]

use std::future::{Future, IntoFuture};
use std::path::Path;
use std::time::Duration;

use anyhow::{Context, anyhow, bail};
use neurosym_proto::{
    Codec, DecodeLimits, ErrorReply, Forecast, Health, ModelList, Snapshot, Stats, keys,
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

/// The test configuration: `dir` as models folder, 50 ms polls, 2 workers, defaults otherwise.
pub fn test_config(dir: &Path) -> ServeConfig {
    ServeConfig {
        models_dir: dir.to_path_buf(),
        poll_interval_ms: POLL.as_millis() as u64,
        workers: std::num::NonZeroUsize::new(2).expect("2 is not zero"),
        ..ServeConfig::default()
    }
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

/// A peer configuration that listens on `listen` and connects to `connect`, nothing else
/// (multicast scouting and gossip off).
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

/// [`peer_config`] that connects to `endpoint` only, retrying every 100–200 ms: a session that
/// is back quickly once a restarted server listens there again.
pub fn reconnecting_config(endpoint: &str) -> anyhow::Result<zenoh::Config> {
    let mut config = peer_config(&[], &[endpoint])?;
    config
        .insert_json5(
            "connect/retry",
            r#"{ period_init_ms: 100, period_max_ms: 200, period_increase_factor: 1 }"#,
        )
        .map_err(|e| anyhow!("{e}"))?;
    Ok(config)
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
    /// The models folder of [`start_cv_server`], removed with the server.
    _models: Option<tempfile::TempDir>,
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
    start_server_on(cfg, &free_endpoint()?).await
}

/// A server of the built-in `cv` only (an empty temporary models folder), on a free port.
pub async fn start_cv_server() -> anyhow::Result<TestServer> {
    start_cv_server_on(&free_endpoint()?).await
}

/// [`start_cv_server`] listening on `endpoint` (e.g. again where a stopped one listened).
pub async fn start_cv_server_on(endpoint: &str) -> anyhow::Result<TestServer> {
    let models = tempfile::tempdir()?;
    let mut server = start_server_on(test_config(models.path()), endpoint).await?;
    server._models = Some(models);
    Ok(server)
}

/// Starts `neurosym_server::run(cfg, ..)` listening on `endpoint` (`tcp/127.0.0.1:<port>`) and
/// returns once it answers.
pub async fn start_server_on(cfg: ServeConfig, endpoint: &str) -> anyhow::Result<TestServer> {
    start_replica(cfg, endpoint, &[]).await
}

/// [`start_server_on`], the server's session also connected to `peers` (other replicas'
/// endpoints: replicas that see each other, as behind a router).
pub async fn start_replica(
    cfg: ServeConfig,
    endpoint: &str,
    peers: &[&str],
) -> anyhow::Result<TestServer> {
    init_logs();
    let endpoint = endpoint.to_string();
    let port = port_of(&endpoint)?;
    let server_config = peer_config(&[&endpoint], peers)?;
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
        zenoh::open(peer_config(&[], &[&endpoint])?),
    )
    .await?
    .map_err(|e| anyhow!("opening the client session: {e}"))?;
    let mut server = TestServer {
        endpoint,
        client,
        zid: String::new(),
        shutdown: Some(tx),
        handle: Some(handle),
        _models: None,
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

impl Drop for TestServer {
    /// A test that fails before `stop` still shuts its server down.
    fn drop(&mut self) {
        self.trigger_shutdown();
    }
}

/// Decodes a predict reply in `codec`, checking the reply's encoding.
pub fn decode_reply(reply: RawReply, codec: Codec) -> anyhow::Result<Result<Forecast, ErrorReply>> {
    let limits = DecodeLimits::new(64 << 20);
    let check = |what: &str, encoding: &str| -> anyhow::Result<()> {
        if encoding != codec.encoding() {
            bail!(
                "{what} came back in {encoding}, expected {}",
                codec.encoding()
            );
        }
        Ok(())
    };
    match reply {
        Ok((bytes, encoding)) => {
            check("forecast", &encoding)?;
            Ok(Ok(codec.decode(&bytes, &limits)?))
        }
        Err((bytes, encoding)) => {
            check("error reply", &encoding)?;
            Ok(Err(codec.decode(&bytes, &limits)?))
        }
    }
}
