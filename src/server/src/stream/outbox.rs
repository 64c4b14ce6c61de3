//! `Outbox`: what the stream threads publish: forecasts on `neurosym/v1/forecast/<stream>`,
//! error replies on `neurosym/v1/forecast/<stream>/error`, in the stream's codec.

use std::sync::Arc;
use std::time::Instant;

use neurosym_proto::{Codec, ErrorReply, Forecast, keys};
use tracing::{debug, warn};
use zenoh::Wait;

use crate::stats::micros;
use crate::stream::counters::StreamCounters;
use crate::stream::error::StreamError;

/// Publishes for the streams over one session.
#[derive(Debug, Clone)]
pub struct Outbox {
    session: zenoh::Session,
    counters: Arc<StreamCounters>,
}

impl Outbox {
    /// An outbox over `session`, counting into `counters`.
    pub fn new(session: zenoh::Session, counters: Arc<StreamCounters>) -> Self {
        Self { session, counters }
    }

    /// Publishes a stream's forecast of a frame that arrived at `arrived` (filling in
    /// `timings.total_us`), counted `ok` with its latency.
    pub fn forecast(&self, stream: &str, codec: Codec, mut forecast: Forecast, arrived: Instant) {
        let total_us = micros(arrived.elapsed());
        forecast.timings.total_us = total_us;
        match codec.encode(&forecast) {
            Ok(bytes) => {
                self.put(&keys::forecast(stream), codec, bytes);
                let model = &forecast.model.name;
                self.counters.forecasts.record_outcome(model, None);
                self.counters
                    .forecasts
                    .record_request(model, total_us, forecast.timings.queue_us);
            }
            Err(e) => {
                let err = StreamError::Serve(e.into());
                self.forecast_error(stream, codec, &forecast.request_id, &err);
            }
        }
    }

    /// Publishes the error of a failed forecast, counted by its code.
    pub fn forecast_error(&self, stream: &str, codec: Codec, request_id: &str, err: &StreamError) {
        self.error(stream, codec, request_id, err);
        self.counters.forecasts.record_outcome("", Some(err.code()));
    }

    /// Publishes an error reply on the stream's error key.
    pub fn error(&self, stream: &str, codec: Codec, request_id: &str, err: &StreamError) {
        let reply = ErrorReply::new(request_id, err.code(), err.to_string());
        debug!(stream, code = %reply.code, message = %reply.message, "stream error");
        let (codec, bytes) = match codec.encode(&reply) {
            Ok(bytes) => (codec, bytes),
            // An ErrorReply always encodes; JSON rather than nothing.
            Err(_) => (Codec::Json, serde_json::to_vec(&reply).unwrap_or_default()),
        };
        self.put(&keys::stream_error(stream), codec, bytes);
    }

    fn put(&self, key: &str, codec: Codec, bytes: Vec<u8>) {
        if let Err(e) = self
            .session
            .put(key, bytes)
            .encoding(codec.encoding())
            .wait()
        {
            warn!(cause = %e, key, "publishing failed");
        }
    }
}
