//! The streaming mode: planners publish frames ([`Observation`]: current positions only) on
//! `neurosym/v1/observe/<stream>`; the server keeps each stream's history and publishes a
//! [`Forecast`] on `neurosym/v1/forecast/<stream>` per frame (or per `forecast_interval_s`),
//! with the model and options the frame asks for; refused frames and failed forecasts are
//! published as an `ErrorReply` on `neurosym/v1/forecast/<stream>/error`.
//!
//! # Threads and backpressure
//!
//! - The subscriber callback (a zenoh thread) only pushes the raw frame into the inbox (a
//!   [`BatchQueue`] dropping its oldest frame when full: `frames.dropped`).
//! - One stream thread ([`ingest`]) decodes frames in order and owns the [`table`] of
//!   histories; a due forecast goes into the **predict queue** as a [`StreamRequest`], where a
//!   newer forecast of the same stream replaces a waiting one (`forecasts_dropped`), and a full
//!   queue publishes `overloaded`.
//! - The inference workers serve it as they serve predict queries (batched with them, the same
//!   deadline check, errors and counters) and the request publishes the answer ([`request`]).
//!
//! Nothing queues without bound: the inbox and the predict queue are bounded, the predict queue
//! holds at most one forecast per stream, and streams are bounded by `stream.max_streams`.
//!
//! # Several replicas
//!
//! Every replica subscribes to every stream's frames, but only one serves each stream: its
//! owner among the live replicas ([`Owners`]: rendezvous hashing over their liveliness tokens).
//! The others count the frame (`frames.elsewhere`) and leave it. When the owner goes, the
//! stream moves to the next replica in its ranking, which starts it with a clean history.
//!
//! # Restarts
//!
//! Histories live in memory only. A restarted server starts every stream with a clean
//! history: the same key keeps working (zenoh's subscriber matches it again), the first
//! forecasts warn `short_history` until the stream has a window of frames again.
//!
//! [`Observation`]: neurosym_proto::Observation
//! [`Forecast`]: neurosym_proto::Forecast

mod counters;
mod error;
mod ingest;
mod outbox;
mod owner;
mod request;
mod sink;
mod table;

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::Instant;

use anyhow::{Context, anyhow};
use neurosym_proto::{Codec, StreamStats, keys};
use tracing::{error, warn};
use zenoh::pubsub::Subscriber;
use zenoh::sample::Sample;

pub use error::StreamError;
pub use owner::Owners;
pub use request::{Reply, StreamRequest};
pub use sink::{ForecastSink, Submitted};
pub use table::{Due, StreamTable};

use crate::config::ServeConfig;
use crate::queue::BatchQueue;
use counters::{StreamCounters, add};
use ingest::{Ingest, RawFrame};
use outbox::Outbox;

/// The running streaming mode: its subscriber and threads.
pub struct StreamService {
    inbox: Arc<BatchQueue<RawFrame>>,
    counters: Arc<StreamCounters>,
    threads: Mutex<Vec<JoinHandle<()>>>,
    subscriber: Mutex<Option<Subscriber<()>>>,
}

impl std::fmt::Debug for StreamService {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StreamService")
            .field("threads", &lock(&self.threads).len())
            .finish_non_exhaustive()
    }
}

impl StreamService {
    /// Starts the stream thread, which hands due forecasts to `sink` (the predict queue), and
    /// subscribes to `neurosym/v1/observe/*`, serving the streams this replica (`zid`) owns
    /// (nothing when `stream.enabled` is off: the counters stay zero).
    pub async fn start(
        session: &zenoh::Session,
        cfg: Arc<ServeConfig>,
        sink: Arc<dyn ForecastSink>,
        zid: &str,
    ) -> anyhow::Result<Self> {
        let counters = Arc::new(StreamCounters::default());
        let inbox = Arc::new(BatchQueue::new(cfg.stream.inbox_capacity.get()));
        let service = Self {
            inbox: inbox.clone(),
            counters: counters.clone(),
            threads: Mutex::new(Vec::new()),
            subscriber: Mutex::new(None),
        };
        if !cfg.stream.enabled {
            return Ok(service);
        }
        let outbox = Outbox::new(session.clone(), counters.clone());
        let ingest = {
            let (inbox, counters) = (inbox.clone(), counters.clone());
            std::thread::Builder::new()
                .name("neurosym-stream".into())
                .spawn(move || {
                    Ingest {
                        cfg: &cfg,
                        inbox: &inbox,
                        sink: sink.as_ref(),
                        outbox: &outbox,
                        counters: &counters,
                    }
                    .run()
                })
        };
        let thread = ingest.context("cannot start the stream thread")?;
        lock(&service.threads).push(thread);
        let owners = Owners::start(session, zid).await?;
        let subscriber = session
            .declare_subscriber(keys::OBSERVE_ANY)
            .callback(move |sample| on_frame(&inbox, &counters, &owners, sample))
            .await
            .map_err(|e| anyhow!("cannot subscribe to {}: {e}", keys::OBSERVE_ANY))?;
        *lock(&service.subscriber) = Some(subscriber);
        Ok(service)
    }

    /// Counters for the stats reply.
    pub fn stats(&self) -> StreamStats {
        self.counters.summary()
    }

    /// Unsubscribes, lets the stream thread queue what was received, and waits for it (call it
    /// before the predict queue closes, so those forecasts are still served).
    pub async fn stop(&self) {
        let subscriber = lock(&self.subscriber).take();
        if let Some(subscriber) = subscriber
            && let Err(e) = subscriber.undeclare().await
        {
            warn!(cause = %e, "unsubscribing from {} failed", keys::OBSERVE_ANY);
        }
        self.inbox.close();
        let threads = std::mem::take(&mut *lock(&self.threads));
        let joined =
            tokio::task::spawn_blocking(move || threads.into_iter().all(|t| t.join().is_ok()))
                .await;
        if !matches!(joined, Ok(true)) {
            error!("a stream thread panicked");
        }
    }
}

impl Drop for StreamService {
    /// A service dropped without `stop` (a failed start) still lets its threads exit.
    fn drop(&mut self) {
        self.inbox.close();
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The subscriber callback: count, and queue the raw frame of a stream this replica owns
/// (dropping the oldest when full).
fn on_frame(
    inbox: &BatchQueue<RawFrame>,
    counters: &StreamCounters,
    owners: &Owners,
    sample: Sample,
) {
    add(&counters.received, 1);
    let Some(stream) = keys::stream_from_observe_key(sample.key_expr().as_str()) else {
        // A key the wildcard matched that is no plain name: there is no stream to answer on.
        add(&counters.rejected, 1);
        return;
    };
    if !owners.owns(stream) {
        add(&counters.elsewhere, 1);
        return;
    }
    let payload = sample.payload().clone();
    let first = payload
        .slices()
        .flat_map(|s| s.iter())
        .copied()
        .find(|b| !matches!(b, b' ' | b'\t' | b'\n' | b'\r'));
    let codec = Codec::detect(&sample.encoding().to_string(), first.as_slice());
    let frame = RawFrame {
        stream: stream.to_string(),
        payload,
        codec,
        arrived: Instant::now(),
    };
    if inbox.push_dropping_oldest(frame).is_some() {
        add(&counters.dropped, 1);
    }
}
