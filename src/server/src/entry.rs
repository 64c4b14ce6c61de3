//! `Entry`: every way into the worker pool, as one request type. A predict query and a stream's
//! due forecast wait in the same queue and are batched together (same model, same forward); only
//! how the snapshot is had and how the answer leaves differ (docs/architecture.md, "One
//! forecast path").

use std::time::Instant;

use neurosym_proto::{Forecast, Snapshot};

use crate::config::Limits;
use crate::error::ServeError;
use crate::queue::{BatchQueue, PushError};
use crate::reply::Responder;
use crate::stream::{ForecastSink, StreamRequest, Submitted};
use crate::worker::{Job, Request};

/// A queued forecast request from any entry point.
#[derive(Debug)]
pub enum Entry {
    /// A predict query, answered on its zenoh query.
    Query(Responder),
    /// A history's due forecast (a stream's, a ROS 2 topic's), published where it says.
    Stream(StreamRequest),
}

impl Entry {
    /// The key a history's request is latest for (a stream, a ROS 2 topic).
    pub fn latest_key(&self) -> Option<&str> {
        match self {
            Entry::Query(_) => None,
            Entry::Stream(s) => Some(&s.key),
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

/// The predict queue takes the histories' forecasts: latest per key, and a full or closed queue
/// publishes `overloaded` / `shutting_down` through the request's reply.
impl ForecastSink for BatchQueue<Job<Entry>> {
    fn submit(&self, request: StreamRequest, model: String) -> Submitted {
        let key = request.key.clone();
        let job = Job {
            request: Entry::Stream(request),
            model,
        };
        match self.push_replacing(job, |waiting| waiting.request.latest_key() == Some(&key)) {
            Ok(None) => Submitted::Queued,
            // The stale forecast is superseded: nothing is published for it.
            Ok(Some(_stale)) => Submitted::ReplacedStale,
            Err(PushError::Full(job)) => {
                job.request.refuse(ServeError::Overloaded {
                    capacity: self.capacity(),
                });
                Submitted::Refused
            }
            Err(PushError::Closed(job)) => {
                job.request.refuse(ServeError::ShuttingDown);
                Submitted::Refused
            }
        }
    }
}
