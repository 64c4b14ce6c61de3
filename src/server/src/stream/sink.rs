//! `ForecastSink`: where the stream thread hands its due forecasts. The server's sink is the
//! predict queue (`crate::entry`), so streams reach the workers without the stream module knowing
//! the queue's request type.

use crate::stream::request::StreamRequest;

/// What became of a submitted forecast.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Submitted {
    /// Queued.
    Queued,
    /// Queued in the place of the stream's waiting forecast, which is dropped unanswered (stale).
    ReplacedStale,
    /// Not queued (full, or shutting down); the sink published the error on the stream's key.
    Refused,
}

/// Takes stream forecasts for the workers.
pub trait ForecastSink: Send + Sync + std::fmt::Debug {
    /// Queues `request` for its model, latest per stream.
    fn submit(&self, request: StreamRequest, model: String) -> Submitted;
}
