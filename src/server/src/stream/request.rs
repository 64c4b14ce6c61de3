//! `StreamRequest`: a forecast that a history made due (a stream's frame, a ROS 2 message), as a
//! request of the worker pool, so it takes the very path a predict query takes (the same queue,
//! batches, deadline check, errors and counters). Where its answer goes is its [`Reply`].

use std::time::Instant;

use neurosym_proto::{Codec, Forecast, Snapshot};

use crate::config::Limits;
use crate::error::ServeError;
use crate::stream::outbox::Outbox;
use crate::worker::Request;

/// Where a history's forecast is published.
pub trait Reply: Send + std::fmt::Debug {
    /// Publishes the forecast of input that arrived at `arrived`.
    fn forecast(self: Box<Self>, forecast: Forecast, arrived: Instant);
    /// Publishes why there is no forecast.
    fn error(self: Box<Self>, request_id: &str, err: ServeError);
}

/// One due forecast, waiting in the predict queue.
#[derive(Debug)]
pub struct StreamRequest {
    /// Its key for "latest per key": a newer forecast of the same key replaces it.
    pub key: String,
    /// The snapshot the history made; taken by the worker.
    snapshot: Option<Snapshot>,
    /// When its input arrived.
    arrived: Instant,
    /// Where the answer goes.
    reply: Box<dyn Reply>,
}

impl StreamRequest {
    /// The request of `snapshot` under `key`, from input that arrived at `arrived`.
    pub fn new(key: String, snapshot: Snapshot, arrived: Instant, reply: Box<dyn Reply>) -> Self {
        Self {
            key,
            snapshot: Some(snapshot),
            arrived,
            reply,
        }
    }

    /// Publishes `err` without a forecast (queue full, shutting down).
    pub fn refuse(self, err: ServeError) {
        let request_id = self
            .snapshot
            .as_ref()
            .map_or(String::new(), |s| s.request_id.clone());
        self.answer(&request_id, Err(err));
    }
}

impl Request for StreamRequest {
    /// The history's snapshot (validated when its input was ingested; the worker checks it
    /// again as it checks every request).
    fn snapshot(&mut self, _limits: &Limits) -> Result<Snapshot, ServeError> {
        self.snapshot
            .take()
            .ok_or_else(|| ServeError::Internal("a stream request was read twice".into()))
    }

    fn arrived(&self) -> Instant {
        self.arrived
    }

    fn answer(self, request_id: &str, result: Result<Forecast, ServeError>) {
        match result {
            Ok(forecast) => self.reply.forecast(forecast, self.arrived),
            Err(e) => self.reply.error(request_id, e),
        }
    }
}

/// A stream's reply: `neurosym/v1/forecast/<stream>`, or its error key, in the frame's codec.
#[derive(Debug)]
pub struct StreamReply {
    /// The stream.
    pub stream: String,
    /// The frame's codec.
    pub codec: Codec,
    /// The publisher.
    pub outbox: Outbox,
}

impl Reply for StreamReply {
    fn forecast(self: Box<Self>, forecast: Forecast, arrived: Instant) {
        self.outbox
            .forecast(&self.stream, self.codec, forecast, arrived);
    }

    fn error(self: Box<Self>, request_id: &str, err: ServeError) {
        self.outbox
            .forecast_error(&self.stream, self.codec, request_id, &err.into());
    }
}
