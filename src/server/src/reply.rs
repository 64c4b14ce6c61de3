//! Answering a predict query exactly once: [`Responder`] owns the zenoh `Query` until it has
//! replied, and [`error_reply`] is the one mapping from [`ServeError`] to a wire `ErrorReply`.
//!
//! A `Responder` is the transport side of a queued request: it gives the workers the payload and
//! takes their answer ([`Request`]), then sends it. One that is dropped without replying (a bug,
//! or a panic unwinding through a worker) answers `internal` from its `Drop`, so no query is ever
//! left without a reply. Replying drops the `Query`, which tells zenoh the query is complete.

use std::borrow::Cow;
use std::sync::Arc;
use std::time::Instant;

use neurosym_proto::{Codec, ErrorCode, ErrorReply, Forecast};
use serde::Serialize;
use tracing::{debug, warn};
use zenoh::Wait;
use zenoh::query::Query;

use crate::error::ServeError;
use crate::stats::{ServerStats, micros};
use crate::worker::Request;

/// The wire code of a failure.
pub fn error_code(err: &ServeError) -> ErrorCode {
    match err {
        ServeError::Decode(e) => e.code(),
        ServeError::NoModelInKey { .. }
        | ServeError::LimitExceeded { .. }
        | ServeError::NonFinite { .. }
        | ServeError::EmptyId { .. }
        | ServeError::DuplicateId { .. }
        | ServeError::History { .. }
        | ServeError::BadOption { .. }
        | ServeError::Scene { .. }
        | ServeError::HorizonTooLong { .. } => ErrorCode::BadRequest,
        ServeError::UnknownModel { .. } => ErrorCode::UnknownModel,
        ServeError::Overloaded { .. } => ErrorCode::Overloaded,
        ServeError::ShuttingDown => ErrorCode::ShuttingDown,
        ServeError::Inference { .. } | ServeError::Encode(_) | ServeError::Internal(_) => {
            ErrorCode::Internal
        }
    }
}

/// The `ErrorReply` that answers `err` for the request `request_id` (`""` if unknown).
pub fn error_reply(err: &ServeError, request_id: &str) -> ErrorReply {
    ErrorReply::new(request_id, error_code(err), err.to_string())
}

/// The one answer a predict query will get. See the module docs.
pub struct Responder {
    query: Option<Query>,
    codec: Codec,
    arrived: Instant,
    request_id: String,
    stats: Arc<ServerStats>,
}

impl std::fmt::Debug for Responder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Responder")
            .field(
                "key",
                &self
                    .query
                    .as_ref()
                    .map(|q| q.key_expr().as_str().to_string()),
            )
            .field("codec", &self.codec)
            .field("request_id", &self.request_id)
            .finish()
    }
}

impl Responder {
    /// Takes charge of `query`, which arrived at `arrived` and is answered in `codec`.
    pub fn new(query: Query, codec: Codec, arrived: Instant, stats: Arc<ServerStats>) -> Self {
        Self {
            query: Some(query),
            codec,
            arrived,
            request_id: String::new(),
            stats,
        }
    }

    /// Replies with `forecast`, filling in `timings.total_us`; `queue_us` is recorded in stats.
    fn send_forecast(mut self, mut forecast: Forecast) {
        let Some(query) = self.query.take() else {
            return;
        };
        let total_us = micros(self.arrived.elapsed());
        forecast.timings.total_us = total_us;
        match self.codec.encode(&forecast) {
            Ok(bytes) => {
                let key = query.key_expr().clone();
                if let Err(e) = query
                    .reply(key, bytes)
                    .encoding(self.codec.encoding())
                    .wait()
                {
                    warn!(cause = %e, request_id = %forecast.request_id, "sending a forecast failed");
                }
                self.stats.record_outcome(None);
                self.stats
                    .record_request(total_us, forecast.timings.queue_us);
            }
            Err(e) => {
                self.query = Some(query);
                self.send_error(&ServeError::Encode(e));
            }
        }
    }

    /// Replies with a body that is not a forecast (the QTC labels), built by `body` from the
    /// microseconds since arrival; counted `ok` with its latency and `queue_us`.
    pub fn send_body<T: Serialize>(
        mut self,
        request_id: &str,
        queue_us: u64,
        body: impl FnOnce(u64) -> T,
    ) {
        request_id.clone_into(&mut self.request_id);
        let Some(query) = self.query.take() else {
            return;
        };
        let total_us = micros(self.arrived.elapsed());
        match self.codec.encode(&body(total_us)) {
            Ok(bytes) => {
                let key = query.key_expr().clone();
                if let Err(e) = query
                    .reply(key, bytes)
                    .encoding(self.codec.encoding())
                    .wait()
                {
                    warn!(cause = %e, request_id, "sending a reply failed");
                }
                self.stats.record_outcome(None);
                self.stats.record_request(total_us, queue_us);
            }
            Err(e) => {
                self.query = Some(query);
                self.send_error(&ServeError::Encode(e));
            }
        }
    }

    /// Replies with the error reply of `err`.
    pub fn send_error(mut self, err: &ServeError) {
        if let Some(query) = self.query.take() {
            reply_error(
                &query,
                self.codec,
                &error_reply(err, &self.request_id),
                &self.stats,
            );
        }
    }
}

impl Request for Responder {
    /// The query's payload (empty if it has none). Borrowed when zenoh holds it contiguously.
    fn payload(&self) -> Cow<'_, [u8]> {
        self.query
            .as_ref()
            .and_then(Query::payload)
            .map(|p| p.to_bytes())
            .unwrap_or(Cow::Borrowed(&[]))
    }

    fn codec(&self) -> Codec {
        self.codec
    }

    fn arrived(&self) -> Instant {
        self.arrived
    }

    /// Sends the worker's answer: the forecast, or the error reply echoing `request_id`.
    fn answer(mut self, request_id: &str, result: Result<Forecast, ServeError>) {
        request_id.clone_into(&mut self.request_id);
        match result {
            Ok(forecast) => self.send_forecast(forecast),
            Err(err) => self.send_error(&err),
        }
    }
}

impl Drop for Responder {
    fn drop(&mut self) {
        if let Some(query) = self.query.take() {
            let err = ServeError::Internal(
                "the server dropped this request without answering it (a bug)".into(),
            );
            warn!(request_id = %self.request_id, "request dropped unanswered; replying internal");
            reply_error(
                &query,
                self.codec,
                &error_reply(&err, &self.request_id),
                &self.stats,
            );
        }
    }
}

/// Sends `reply` with `reply_err` in `codec` (JSON if that fails) and counts it.
fn reply_error(query: &Query, codec: Codec, reply: &ErrorReply, stats: &ServerStats) {
    debug!(code = %reply.code, request_id = %reply.request_id, message = %reply.message, "error reply");
    let (codec, bytes) = match codec.encode(reply) {
        Ok(bytes) => (codec, bytes),
        // An ErrorReply always encodes; fall back to JSON rather than leave the query unanswered.
        Err(_) => (Codec::Json, serde_json::to_vec(reply).unwrap_or_default()),
    };
    if let Err(e) = query.reply_err(bytes).encoding(codec.encoding()).wait() {
        warn!(cause = %e, code = %reply.code, "sending an error reply failed");
    }
    stats.record_outcome(Some(reply.code));
}
