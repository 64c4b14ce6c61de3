//! The QTC labeller as a service: `neurosym/v1/qtc` (declared `complete`), a [`Snapshot`] in,
//! the pairwise QTC states and alpha weights out ([`QtcLabels`]), options as selector
//! parameters ([`QtcParams`]).
//!
//! Handled like predict: the zenoh callback only checks the payload size and queues the query
//! (full → `overloaded`, draining → `shutting_down`); one dedicated thread, `neurosym-qtc`,
//! decodes, validates, labels and replies through a [`Responder`] (exactly one reply, in the
//! request's codec, errors as `ErrorReply`). Its counters are its own [`ServerStats`], reported
//! as `qtc` in the stats reply.
//!
//! [`Snapshot`]: neurosym_proto::Snapshot
//! [`QtcLabels`]: neurosym_proto::QtcLabels

mod label;

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::Instant;

use anyhow::anyhow;
use neurosym_proto::{DecodeError, QtcParams, QtcStats, Timings, keys};
use tracing::{error, warn};
use zenoh::query::{Query, Queryable};

use crate::config::ServeConfig;
use crate::error::ServeError;
use crate::queue::{BatchQueue, PushError};
use crate::registry::ModelRegistry;
use crate::reply::Responder;
use crate::reply::request_codec;
use crate::stats::{ServerStats, micros};
use crate::worker::Request;
use label::{Labellers, label};

/// One accepted labelling query.
struct Job {
    request: Responder,
    /// The selector parameters, as written.
    params: String,
}

/// The running labeller: its queryable, queue and thread.
pub struct QtcService {
    queue: Arc<BatchQueue<Job>>,
    thread: Mutex<Option<JoinHandle<()>>>,
    queryable: Mutex<Option<Queryable<()>>>,
    stats: Arc<ServerStats>,
}

impl std::fmt::Debug for QtcService {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QtcService")
            .field("queued", &self.queue.len())
            .finish_non_exhaustive()
    }
}

impl QtcService {
    /// Starts the thread and declares the queryable.
    pub async fn start(
        session: &zenoh::Session,
        cfg: Arc<ServeConfig>,
        registry: Arc<ModelRegistry>,
    ) -> anyhow::Result<Self> {
        let stats = Arc::new(ServerStats::new());
        let queue = Arc::new(BatchQueue::new(cfg.queue_capacity.get()));
        let thread = {
            let (queue, cfg) = (queue.clone(), cfg.clone());
            std::thread::Builder::new()
                .name("neurosym-qtc".into())
                .spawn(move || work(&queue, &cfg, &registry))?
        };
        let service = Self {
            queue,
            thread: Mutex::new(Some(thread)),
            queryable: Mutex::new(None),
            stats,
        };
        let (queue, stats) = (service.queue.clone(), service.stats.clone());
        let limit = cfg.limits.max_payload_bytes;
        let queryable = session
            .declare_queryable(keys::QTC)
            .complete(true)
            .callback(move |query| on_query(&queue, &stats, limit, query))
            .await
            .map_err(|e| anyhow!("cannot declare {}: {e}", keys::QTC))?;
        *lock(&service.queryable) = Some(queryable);
        Ok(service)
    }

    /// Counters for the stats reply.
    pub fn stats(&self) -> QtcStats {
        QtcStats {
            requests: self.stats.outcomes(),
            latency_us: self.stats.latency(),
        }
    }

    /// Refuses new queries (`shutting_down`); the queued ones are still answered.
    pub fn drain(&self) {
        self.queue.close();
    }

    /// Drains, waits for the thread, undeclares the queryable.
    pub async fn stop(&self) {
        self.queue.close();
        let thread = lock(&self.thread).take();
        if let Some(thread) = thread {
            let joined = tokio::task::spawn_blocking(move || thread.join()).await;
            if !matches!(joined, Ok(Ok(()))) {
                error!("the qtc thread panicked");
            }
        }
        let queryable = lock(&self.queryable).take();
        if let Some(queryable) = queryable
            && let Err(e) = queryable.undeclare().await
        {
            warn!(cause = %e, "undeclaring {} failed", keys::QTC);
        }
    }
}

impl Drop for QtcService {
    /// A service dropped without `stop` (a failed start) still lets its thread exit.
    fn drop(&mut self) {
        self.queue.close();
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

fn on_query(queue: &BatchQueue<Job>, stats: &Arc<ServerStats>, limit: usize, query: Query) {
    let arrived = Instant::now();
    let size = query.payload().map_or(0, |p| p.len());
    let codec = request_codec(&query);
    let params = query.parameters().as_str().to_owned();
    let request = Responder::new(query, codec, arrived, stats.clone());
    if size > limit {
        return request.send_error(&ServeError::Decode(DecodeError::TooLarge { size, limit }));
    }
    match queue.try_push(Job { request, params }) {
        Ok(()) => {}
        Err(PushError::Full(job)) => job.request.send_error(&ServeError::Overloaded {
            capacity: queue.capacity(),
        }),
        Err(PushError::Closed(job)) => job.request.send_error(&ServeError::ShuttingDown),
    }
}

fn work(queue: &BatchQueue<Job>, cfg: &ServeConfig, registry: &ModelRegistry) {
    let mut labellers = Labellers::default();
    while let Some(job) = queue.pop() {
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            serve(job, cfg, registry, &mut labellers);
        }));
        if outcome.is_err() {
            // The unwinding dropped the Responder, which answered `internal`.
            error!("labelling panicked; the query was answered `internal`");
        }
    }
}

fn serve(job: Job, cfg: &ServeConfig, registry: &ModelRegistry, labellers: &mut Labellers) {
    let Job {
        mut request,
        params,
    } = job;
    let queue_us = micros(Instant::now().saturating_duration_since(request.arrived()));
    let snapshot = match request.snapshot(&cfg.limits) {
        Ok(snapshot) => snapshot,
        Err(e) => return request.answer("", Err(e)),
    };
    let params = match QtcParams::parse(&params) {
        Ok(params) => params,
        Err(e) => {
            let err = ServeError::BadOption {
                option: "selector parameters",
                reason: e.to_string(),
            };
            return request.answer(&snapshot.request_id, Err(err));
        }
    };
    let catalog = registry.snapshot();
    let Some(model) = catalog.resolve(keys::DEFAULT_MODEL) else {
        let err = ServeError::UnknownModel {
            name: keys::DEFAULT_MODEL.into(),
            available: catalog.names(),
        };
        return request.answer(&snapshot.request_id, Err(err));
    };
    let timings = Timings {
        queue_us,
        batch_size: 1,
        ..Timings::default()
    };
    match label(&snapshot, &params, model, cfg, labellers, timings) {
        Ok(labels) => request.send_body(&snapshot.request_id, queue_us, move |total_us| {
            let mut labels = labels;
            labels.timings.total_us = total_us;
            labels
        }),
        Err(e) => request.answer(&snapshot.request_id, Err(e)),
    }
}
