//! Answering a predict query exactly once: [`Responder`] owns the zenoh `Query` until it has
//! replied, and [`error_reply`] is the one mapping from [`ServeError`] to a wire `ErrorReply`.
//!
//! A `Responder` is the transport side of a queued request: it gives the workers the snapshot and
//! takes their answer ([`Request`]), then sends it. One that is dropped without replying (a bug,
//! or a panic unwinding through a worker) answers `internal` from its `Drop`, so no query is ever
//! left without a reply. Replying drops the `Query`, which tells zenoh the query is complete.
//!
//! Every error reply is logged here, once, with its request id, code and model ([`log_error`]):
//! `error` for `internal`, `debug` for `overloaded` (load shedding: counted in stats and
//! metrics), `info` for the rest (docs/operations.md, "Logs").

use std::borrow::Cow;
use std::sync::Arc;
use std::time::Instant;

use neurosym_proto::{Codec, ErrorCode, ErrorReply, Forecast, Snapshot};
use serde::Serialize;
use tracing::{debug, error, info, warn};
use zenoh::Wait;
use zenoh::query::Query;

use crate::config::Limits;
use crate::error::ServeError;
use crate::prepare::decode;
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
        ServeError::DeadlineExceeded { .. } => ErrorCode::DeadlineExceeded,
        ServeError::Inference { .. } | ServeError::Encode(_) | ServeError::Internal(_) => {
            ErrorCode::Internal
        }
    }
}

/// The `ErrorReply` that answers `err` for the request `request_id` (`""` if unknown).
pub fn error_reply(err: &ServeError, request_id: &str) -> ErrorReply {
    ErrorReply::new(request_id, error_code(err), err.to_string())
}

/// The codec of a request: its encoding, else a look at the first payload byte.
pub fn request_codec(query: &Query) -> Codec {
    let encoding = query.encoding().map(|e| e.to_string()).unwrap_or_default();
    let first = query.payload().and_then(|p| {
        p.slices()
            .flat_map(|s| s.iter())
            .copied()
            .find(|b| !matches!(b, b' ' | b'\t' | b'\n' | b'\r'))
    });
    Codec::detect(&encoding, first.as_slice())
}

/// The one answer a predict query will get. See the module docs.
pub struct Responder {
    query: Option<Query>,
    codec: Codec,
    arrived: Instant,
    request_id: String,
    /// The model label of the stats and metrics: the resolved model's name, `""` until then.
    model: String,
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
            .field("model", &self.model)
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
            model: String::new(),
            stats,
        }
    }

    /// Labels this request's stats and metrics with `model` (the name its key resolved to).
    pub fn set_model(&mut self, model: &str) {
        model.clone_into(&mut self.model);
    }

    /// Replies with `forecast`, filling in `timings.total_us`; `queue_us` is recorded in stats.
    fn send_forecast(self, mut forecast: Forecast) {
        let (request_id, queue_us) = (forecast.request_id.clone(), forecast.timings.queue_us);
        self.send_body(&request_id, queue_us, move |total_us| {
            forecast.timings.total_us = total_us;
            forecast
        });
    }

    /// Replies with `body(microseconds since arrival)` (a forecast, the QTC labels), counted `ok`
    /// with its latency and `queue_us`.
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
                self.stats.record_outcome(&self.model, None);
                self.stats.record_request(&self.model, total_us, queue_us);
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
            self.reply_error(&query, &error_reply(err, &self.request_id));
        }
    }

    /// Sends `reply` with `reply_err` in this request's codec (JSON if that fails), logs it
    /// and counts it.
    fn reply_error(&self, query: &Query, reply: &ErrorReply) {
        log_error(reply, &self.model);
        let (codec, bytes) = match self.codec.encode(reply) {
            Ok(bytes) => (self.codec, bytes),
            // An ErrorReply always encodes; fall back to JSON rather than leave the query
            // unanswered.
            Err(_) => (Codec::Json, serde_json::to_vec(reply).unwrap_or_default()),
        };
        if let Err(e) = query.reply_err(bytes).encoding(codec.encoding()).wait() {
            warn!(cause = %e, request_id = %reply.request_id, code = %reply.code, "sending an error reply failed");
        }
        self.stats.record_outcome(&self.model, Some(reply.code));
    }
}

/// The one log line of an error reply.
fn log_error(reply: &ErrorReply, model: &str) {
    let (request_id, code, message) = (&reply.request_id, reply.code.as_str(), &reply.message);
    match reply.code {
        ErrorCode::Internal => {
            error!(request_id = %request_id, code, model, detail = %message, "error reply");
        }
        // Load shedding comes by the thousand per second under overload: a line each would
        // cost the cores the shedding saves. Counted in stats and metrics; logged at debug.
        ErrorCode::Overloaded => {
            debug!(request_id = %request_id, code, model, detail = %message, "error reply");
        }
        _ => info!(request_id = %request_id, code, model, detail = %message, "error reply"),
    }
}

impl Request for Responder {
    /// Decodes the query's payload (empty if it has none; borrowed when zenoh holds it
    /// contiguously) in the query's codec.
    fn snapshot(&mut self, limits: &Limits) -> Result<Snapshot, ServeError> {
        let payload = self
            .query
            .as_ref()
            .and_then(Query::payload)
            .map(|p| p.to_bytes())
            .unwrap_or(Cow::Borrowed(&[]));
        decode(self.codec, &payload, limits)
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
            // Its `internal` error reply says so in the log.
            let err = ServeError::Internal(
                "the server dropped this request without answering it (a bug)".into(),
            );
            self.reply_error(&query, &error_reply(&err, &self.request_id));
        }
    }
}
