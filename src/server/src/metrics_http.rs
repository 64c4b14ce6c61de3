//! The `/metrics` endpoint (`--metrics-listen ADDR`): an HTTP/1.1 listener (`hyper`) that
//! answers `GET /metrics` with [`Metrics::render`] of the replica's [`ServerStats`] and anything else with 404 (405 for another
//! method on `/metrics`).
//!
//! It runs on the tokio runtime, never on a worker; a scrape renders the text under the
//! families' read locks (a few hundred lines, tens of µs).

use std::convert::Infallible;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use http_body_util::Full;
use hyper::body::{Bytes, Incoming};
use hyper::header::{CONTENT_TYPE, HeaderValue};
use hyper::server::conn::http1;
use hyper::service::service_fn;
use hyper::{Method, Request, Response, StatusCode};
use hyper_util::rt::TokioIo;
use tokio::net::TcpListener;
use tracing::{info, warn};

use crate::metrics::{self, Metrics};
use crate::stats::ServerStats;

/// The path scrapes ask for.
pub const PATH: &str = "/metrics";

/// How long a connection may stay open (Prometheus keeps one alive between scrapes).
const CONNECTION_TIMEOUT: Duration = Duration::from_secs(300);

/// Binds `addr` and serves `/metrics` until the task is aborted. Binding happens before this
/// returns, so a taken port fails start-up.
pub(crate) async fn listen(
    addr: SocketAddr,
    stats: Arc<ServerStats>,
) -> anyhow::Result<tokio::task::JoinHandle<()>> {
    let listener = TcpListener::bind(addr)
        .await
        .with_context(|| format!("cannot listen for metrics scrapes on {addr}"))?;
    info!(addr = %listener.local_addr().unwrap_or(addr), path = PATH, "serving Prometheus metrics");
    Ok(tokio::spawn(async move {
        loop {
            let stream = match listener.accept().await {
                Ok((stream, _)) => stream,
                Err(e) => {
                    // Out of file descriptors and the like: back off rather than spin.
                    warn!(cause = %e, "accepting a metrics connection failed");
                    tokio::time::sleep(Duration::from_millis(100)).await;
                    continue;
                }
            };
            let stats = stats.clone();
            tokio::spawn(async move {
                let service = service_fn(move |req| {
                    let stats = stats.clone();
                    async move { Ok::<_, Infallible>(respond(stats.metrics(), &req)) }
                });
                let conn = http1::Builder::new().serve_connection(TokioIo::new(stream), service);
                // A connection that outlives its timeout is simply dropped.
                if let Ok(Err(e)) = tokio::time::timeout(CONNECTION_TIMEOUT, conn).await {
                    warn!(cause = %e, "a metrics connection failed");
                }
            });
        }
    }))
}

fn respond(metrics: &Metrics, req: &Request<Incoming>) -> Response<Full<Bytes>> {
    let (status, content_type, body) = if req.uri().path() != PATH {
        (
            StatusCode::NOT_FOUND,
            "text/plain",
            "not found; try /metrics\n".to_string(),
        )
    } else if req.method() != Method::GET && req.method() != Method::HEAD {
        (
            StatusCode::METHOD_NOT_ALLOWED,
            "text/plain",
            "use GET\n".to_string(),
        )
    } else {
        match metrics.render() {
            Ok(text) => (StatusCode::OK, metrics::CONTENT_TYPE, text),
            Err(_) => (
                StatusCode::INTERNAL_SERVER_ERROR,
                "text/plain",
                "cannot render the metrics\n".to_string(),
            ),
        }
    };
    let mut response = Response::new(Full::new(Bytes::from(body)));
    *response.status_mut() = status;
    response
        .headers_mut()
        .insert(CONTENT_TYPE, HeaderValue::from_static(content_type));
    response
}
