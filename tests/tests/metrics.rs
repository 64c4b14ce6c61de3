//! `/metrics`: the Prometheus endpoint of `--metrics-listen`, read directly and through a real
//! Prometheus (the Debian package `prometheus`) that scrapes a running server and answers
//! queries on its HTTP API.
//!
//! The Prometheus test needs the `prometheus` binary (`$PROMETHEUS`, or on `PATH`). Where it is
//! missing it runs `apt-get install -y prometheus` (as root, with apt); where that is not
//! possible it says so loudly and passes, unless `NEUROSYM_REQUIRE_PROMETHEUS=1` (set by
//! `.ci/run`), which turns a missing Prometheus into a failure.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use anyhow::{Context, bail};
use neurosym_e2e::{TestServer, eventually, start_server, test_config, walker};
use neurosym_proto::{Codec, ErrorCode, Snapshot};

/// A loopback address on a port that was free a moment ago.
fn free_addr() -> anyhow::Result<SocketAddr> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?.local_addr()?)
}

/// `GET path` over HTTP/1.0 (the test's only HTTP client): status code and body.
fn http_get(addr: SocketAddr, path: &str) -> anyhow::Result<(u16, String)> {
    let mut stream = TcpStream::connect_timeout(&addr, Duration::from_secs(5))?;
    stream.set_read_timeout(Some(Duration::from_secs(10)))?;
    write!(stream, "GET {path} HTTP/1.0\r\nHost: {addr}\r\n\r\n")?;
    let mut raw = String::new();
    stream.read_to_string(&mut raw)?;
    let (head, body) = raw.split_once("\r\n\r\n").context("no end of headers")?;
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .context("no status code")?;
    Ok((status, body.to_string()))
}

/// Percent-encoding of a query-string value (everything but unreserved characters).
fn encode_query(s: &str) -> String {
    s.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => {
                (b as char).to_string()
            }
            _ => format!("%{b:02X}"),
        })
        .collect()
}

fn scene(id: &str) -> Snapshot {
    let mut s = Snapshot::new(
        id,
        10.0,
        "map",
        vec![walker("a", [0.0, 0.0], [1.0, 0.0], 8, 0.4, 10.0)],
    );
    s.options.samples = Some(2);
    s
}

/// A cv server answering `/metrics` on a free port, after 3 forecasts and 1 `bad_request`.
async fn server_with_traffic() -> anyhow::Result<(TestServer, SocketAddr, tempfile::TempDir)> {
    let dir = tempfile::tempdir()?;
    let addr = free_addr()?;
    let mut cfg = test_config(dir.path());
    cfg.metrics_listen = Some(addr);
    let server = start_server(cfg).await?;
    for i in 0..3 {
        let reply = server
            .predict("cv", &scene(&format!("m-{i}")), Codec::Json)
            .await?;
        assert!(reply.is_ok(), "{reply:?}");
    }
    let mut bad = scene("m-bad");
    bad.options.samples = Some(0);
    let reply = server.predict("cv", &bad, Codec::Json).await?;
    assert_eq!(reply.err().map(|e| e.code), Some(ErrorCode::BadRequest));
    Ok((server, addr, dir))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_metrics_endpoint_serves_every_series() -> anyhow::Result<()> {
    let (server, addr, _dir) = server_with_traffic().await?;
    let (status, text) = tokio::task::spawn_blocking(move || http_get(addr, "/metrics")).await??;
    assert_eq!(status, 200, "{text}");
    for line in [
        "neurosym_requests_total{model=\"cv\",code=\"ok\"} 3",
        "neurosym_requests_total{model=\"cv\",code=\"bad_request\"} 1",
        "neurosym_request_duration_seconds_count{model=\"cv\"} 3",
        "neurosym_queue_wait_seconds_count{model=\"cv\"} 3",
        "neurosym_batch_size_count{model=\"cv\"}",
        "neurosym_forward_seconds_bucket{le=",
        "neurosym_queue_depth 0",
        "neurosym_queue_capacity 256",
        "neurosym_model_info{model=\"cv\",version=\"1\",architecture=\"cv\"} 1",
        "neurosym_health_state{state=\"ok\"} 1",
        "neurosym_health_state{state=\"draining\"} 0",
    ] {
        assert!(text.contains(line), "missing {line:?} in\n{text}");
    }
    let (status, _) = tokio::task::spawn_blocking(move || http_get(addr, "/other")).await??;
    assert_eq!(status, 404);
    server.stop().await
}

/// The `prometheus` binary: `$PROMETHEUS`, on `PATH`, or installed with apt now; `None` where
/// none can be had.
fn find_or_install_prometheus() -> Option<PathBuf> {
    let which = || {
        std::env::var_os("PROMETHEUS")
            .map(PathBuf::from)
            .or_else(|| {
                std::env::var_os("PATH").and_then(|paths| {
                    std::env::split_paths(&paths)
                        .map(|p| p.join("prometheus"))
                        .find(|p| p.is_file())
                })
            })
    };
    if let Some(found) = which() {
        return Some(found);
    }
    eprintln!("prometheus not found: trying `apt-get install -y prometheus`");
    let installed = Command::new("apt-get")
        .args(["install", "-y", "-qq", "prometheus"])
        .env("DEBIAN_FRONTEND", "noninteractive")
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if installed { which() } else { None }
}

/// A Prometheus child process, killed when dropped.
struct Prometheus {
    child: Child,
    addr: SocketAddr,
    _dir: tempfile::TempDir,
}

impl Drop for Prometheus {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Prometheus {
    /// Starts `bin` scraping `target`'s `/metrics` every second, with its own storage.
    fn start(bin: &PathBuf, target: SocketAddr) -> anyhow::Result<Self> {
        let dir = tempfile::tempdir()?;
        let config = dir.path().join("prometheus.yml");
        std::fs::write(
            &config,
            format!(
                "global:\n  scrape_interval: 1s\n  scrape_timeout: 1s\nscrape_configs:\n  \
                 - job_name: neurosym\n    static_configs:\n      - targets: ['{target}']\n"
            ),
        )?;
        let addr = free_addr()?;
        let log = std::fs::File::create(dir.path().join("prometheus.log"))?;
        let child = Command::new(bin)
            .arg(format!("--config.file={}", config.display()))
            .arg(format!(
                "--storage.tsdb.path={}",
                dir.path().join("data").display()
            ))
            .arg(format!("--web.listen-address={addr}"))
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .with_context(|| format!("starting {}", bin.display()))?;
        Ok(Self {
            child,
            addr,
            _dir: dir,
        })
    }

    /// The value of the single series `query` selects, once Prometheus has one.
    fn query(&self, query: &str) -> anyhow::Result<Option<(serde_json::Value, f64)>> {
        let path = format!("/api/v1/query?query={}", encode_query(query));
        let Ok((status, body)) = http_get(self.addr, &path) else {
            return Ok(None); // not listening yet
        };
        if status != 200 {
            bail!("{query}: HTTP {status}: {body}");
        }
        let v: serde_json::Value = serde_json::from_str(&body)?;
        let result = &v["data"]["result"];
        let Some(series) = result.as_array().and_then(|r| r.first()) else {
            return Ok(None);
        };
        let value = series["value"][1]
            .as_str()
            .and_then(|s| s.parse().ok())
            .context("a sample value")?;
        Ok(Some((series["metric"].clone(), value)))
    }

    /// Waits until Prometheus is ready to answer queries (`/-/ready` is 200; it is 503 while its
    /// storage starts).
    async fn wait_ready(&self) -> anyhow::Result<()> {
        eventually("Prometheus is ready", || async {
            let ready = tokio::task::block_in_place(|| http_get(self.addr, "/-/ready"));
            Ok(ready.ok().filter(|(status, _)| *status == 200).map(|_| ()))
        })
        .await
    }

    /// Waits for `query` to give `want`.
    async fn wait_for(&self, query: &str, want: f64) -> anyhow::Result<serde_json::Value> {
        eventually(&format!("Prometheus answers {query} = {want}"), || async {
            let got = tokio::task::block_in_place(|| self.query(query))?;
            Ok(got.filter(|(_, v)| *v == want).map(|(labels, _)| labels))
        })
        .await
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_real_prometheus_scrapes_the_server() -> anyhow::Result<()> {
    let Some(bin) = find_or_install_prometheus() else {
        let required = std::env::var_os("NEUROSYM_REQUIRE_PROMETHEUS").is_some_and(|v| v == "1");
        if required {
            bail!("NEUROSYM_REQUIRE_PROMETHEUS=1 but prometheus cannot be found or installed");
        }
        eprintln!(
            "\n*** SKIPPED a_real_prometheus_scrapes_the_server: no `prometheus` binary and \
             `apt-get install -y prometheus` failed (install it, or set PROMETHEUS=/path) ***\n"
        );
        return Ok(());
    };
    let (server, addr, _dir) = server_with_traffic().await?;
    let prometheus = Prometheus::start(&bin, addr)?;
    prometheus.wait_ready().await?;
    prometheus
        .wait_for("neurosym_requests_total{model=\"cv\",code=\"ok\"}", 3.0)
        .await?;
    prometheus
        .wait_for("neurosym_requests_total{code=\"bad_request\"}", 1.0)
        .await?;
    prometheus
        .wait_for("neurosym_request_duration_seconds_count{model=\"cv\"}", 3.0)
        .await?;
    prometheus.wait_for("neurosym_queue_depth", 0.0).await?;
    let info = prometheus
        .wait_for("neurosym_model_info{model=\"cv\"}", 1.0)
        .await?;
    assert_eq!(info["version"], "1", "{info}");
    prometheus
        .wait_for("neurosym_health_state{state=\"ok\"}", 1.0)
        .await?;
    // A later forecast shows up in the next scrape.
    assert!(
        server
            .predict("cv", &scene("m-late"), Codec::Bincode)
            .await?
            .is_ok()
    );
    let labels = prometheus
        .wait_for("neurosym_requests_total{model=\"cv\",code=\"ok\"}", 4.0)
        .await?;
    assert_eq!(labels["job"], "neurosym", "{labels}");
    drop(prometheus);
    server.stop().await
}
