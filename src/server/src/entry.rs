//! `Entry`: every way into the worker pool, as one request type. A predict query and a stream's
//! due forecast wait in the same queue and are batched together (same model, same forward); only
//! how the snapshot is had and how the answer leaves differ (docs/architecture.md, "One
//! forecast path").

use std::time::Instant;

use neurosym_proto::{Forecast, Snapshot};

use crate::config::Limits;
use crate::error::ServeError;
use crate::reply::Responder;
use crate::stream::StreamRequest;
use crate::worker::Request;

/// A queued forecast request from any entry point.
#[derive(Debug)]
pub enum Entry {
    /// A predict query, answered on its zenoh query.
    Query(Responder),
    /// A stream's due forecast, published on the stream's keys.
    Stream(StreamRequest),
}

impl Entry {
    /// The stream a stream request belongs to (its key for "latest per stream").
    pub fn stream(&self) -> Option<&str> {
        match self {
            Entry::Query(_) => None,
            Entry::Stream(s) => Some(&s.stream),
        }
    }

    /// Answers `err` without a forecast (the queue is full or closed).
    pub fn refuse(self, err: ServeError) {
        match self {
            Entry::Query(r) => r.send_error(&err),
            Entry::Stream(r) => r.refuse(err),
        }
    }
}

impl Request for Entry {
    fn snapshot(&mut self, limits: &Limits) -> Result<Snapshot, ServeError> {
        match self {
            Entry::Query(r) => r.snapshot(limits),
            Entry::Stream(r) => r.snapshot(limits),
        }
    }

    fn arrived(&self) -> Instant {
        match self {
            Entry::Query(r) => r.arrived(),
            Entry::Stream(r) => r.arrived(),
        }
    }

    fn answer(self, request_id: &str, result: Result<Forecast, ServeError>) {
        match self {
            Entry::Query(r) => r.answer(request_id, result),
            Entry::Stream(r) => r.answer(request_id, result),
        }
    }
}
