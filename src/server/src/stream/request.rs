//! `StreamRequest`: a stream's due forecast as a request of the worker pool, so a stream
//! forecast takes the very path a predict query takes (the same queue, batches, deadline check,
//! errors and counters) and is published on the stream's keys when answered.

use std::time::Instant;

use neurosym_proto::{Codec, Forecast, Snapshot};

use crate::config::Limits;
use crate::error::ServeError;
use crate::stream::outbox::Outbox;
use crate::stream::table::Due;
use crate::worker::Request;

/// One due forecast of a stream, waiting in the predict queue.
#[derive(Debug)]
pub struct StreamRequest {
    /// The stream, from the frame's key.
    pub stream: String,
    /// The snapshot the stream's history made; taken by the worker.
    snapshot: Option<Snapshot>,
    /// The frame's codec, and of what is published for it.
    codec: Codec,
    /// When the frame arrived.
    arrived: Instant,
    /// Where the answer is published.
    outbox: Outbox,
}

impl StreamRequest {
    /// The request of `due`, from a frame of `stream` that arrived at `arrived` in `codec`.
    pub fn new(stream: String, due: Due, codec: Codec, arrived: Instant, outbox: Outbox) -> Self {
        Self {
            stream,
            snapshot: Some(due.snapshot),
            codec,
            arrived,
            outbox,
        }
    }

    /// Publishes `err` for this frame without a forecast (queue full, shutting down).
    pub fn refuse(self, err: ServeError) {
        let request_id = self
            .snapshot
            .as_ref()
            .map_or(String::new(), |s| s.request_id.clone());
        self.answer(&request_id, Err(err));
    }
}

impl Request for StreamRequest {
    /// The stream's snapshot (validated when its frame was ingested; the worker checks it again
    /// as it checks every request).
    fn snapshot(&mut self, _limits: &Limits) -> Result<Snapshot, ServeError> {
        self.snapshot
            .take()
            .ok_or_else(|| ServeError::Internal("a stream request was read twice".into()))
    }

    fn arrived(&self) -> Instant {
        self.arrived
    }

    /// Publishes the forecast on `neurosym/v1/forecast/<stream>`, or the error on its error key.
    fn answer(self, request_id: &str, result: Result<Forecast, ServeError>) {
        match result {
            Ok(forecast) => self
                .outbox
                .forecast(&self.stream, self.codec, forecast, self.arrived),
            Err(e) => self
                .outbox
                .forecast_error(&self.stream, self.codec, request_id, &e.into()),
        }
    }
}
