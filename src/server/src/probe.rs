//! The container probe: a TCP listener (meant for loopback) that answers every connection with
//! this replica's [`Health`] as one JSON line and closes, and [`probe`], the other end, which
//! `neurosym-server probe` runs as a compose healthcheck or a Kubernetes exec probe.
//!
//! It asks this process alone: no zenoh session, no router, no other replica, so an
//! orchestrator's readiness and liveness checks judge exactly the container they run in.

use std::io::Read;
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use anyhow::Context;
use neurosym_proto::Health;
use tokio::io::AsyncWriteExt;
use tokio::net::TcpListener;
use tracing::{info, warn};

/// How long one probe connection may take to be written before it is dropped.
const WRITE_TIMEOUT: Duration = Duration::from_secs(2);

/// Binds `addr` and answers each connection with `health()` until the task is aborted.
///
/// Binding happens before this returns, so a taken port fails start-up instead of leaving
/// every probe to fail later.
pub(crate) async fn listen<F>(
    addr: SocketAddr,
    health: F,
) -> anyhow::Result<tokio::task::JoinHandle<()>>
where
    F: Fn() -> Health + Send + Sync + 'static,
{
    let listener = TcpListener::bind(addr)
        .await
        .with_context(|| format!("cannot listen for probes on {addr}"))?;
    info!(%addr, "answering health probes");
    Ok(tokio::spawn(async move {
        loop {
            let mut stream = match listener.accept().await {
                Ok((stream, _)) => stream,
                Err(e) => {
                    // Out of file descriptors and the like: back off rather than spin.
                    warn!(cause = %e, "accepting a probe connection failed");
                    tokio::time::sleep(Duration::from_millis(100)).await;
                    continue;
                }
            };
            let mut line = serde_json::to_vec(&health()).unwrap_or_default();
            line.push(b'\n');
            // Answered inline: a probe is a few hundred bytes, written at once.
            if let Ok(Err(e)) = tokio::time::timeout(WRITE_TIMEOUT, stream.write_all(&line)).await {
                warn!(cause = %e, "answering a probe failed");
            }
        }
    }))
}

/// Asks the replica listening for probes on `addr` for its health.
///
/// Fails when nothing answers within `timeout` or the answer is not a [`Health`].
pub fn probe(addr: SocketAddr, timeout: Duration) -> anyhow::Result<Health> {
    let mut stream = TcpStream::connect_timeout(&addr, timeout)
        .with_context(|| format!("no replica answers probes on {addr}"))?;
    stream.set_read_timeout(Some(timeout))?;
    let mut body = Vec::new();
    stream
        .read_to_end(&mut body)
        .with_context(|| format!("reading the probe answer from {addr}"))?;
    serde_json::from_slice(&body).with_context(|| format!("the answer from {addr} is not a health"))
}
