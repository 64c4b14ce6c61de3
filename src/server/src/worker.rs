//! Inference workers: dedicated OS threads (never tokio tasks) that take batches from the
//! queue, run one forward per batch, and reply to every query in it.
//!
//! Per batch, a worker loads the registry once and keeps that snapshot for the whole batch: the
//! batch is the oldest queued request plus every queued request that resolves to the same model
//! in that snapshot (up to `max_batch`). Each request is decoded, validated and prepared on the
//! worker; the ones that fail are answered at once, the rest share one `predict_batch`. If the
//! batch forward fails, each request is retried alone so one bad scene cannot fail the others.
//! A panic is caught per batch: the worker lives on and the batch's unanswered queries get
//! `internal` from their `Responder`s.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

use neurosym_nets::predictor::{PredictJob, Prediction};
use neurosym_proto::{Snapshot, Timings};
use tracing::{debug, error, warn};

use crate::config::ServeConfig;
use crate::error::ServeError;
use crate::forecast::forecast;
use crate::prepare::{PreparedRequest, decode, prepare, validate};
use crate::queue::BatchQueue;
use crate::registry::{ModelRegistry, ServedModel};
use crate::reply::Responder;
use crate::stats::{ServerStats, micros};

/// One accepted predict query.
#[derive(Debug)]
pub struct Job {
    /// Answers the query.
    pub responder: Responder,
    /// The model name in the query's key (a name or `default`), resolved per batch.
    pub model: String,
}

/// What every worker shares.
#[derive(Debug)]
pub struct WorkerContext {
    /// The service configuration.
    pub cfg: Arc<ServeConfig>,
    /// The job queue.
    pub queue: Arc<BatchQueue<Job>>,
    /// The served models.
    pub registry: Arc<ModelRegistry>,
    /// Counters.
    pub stats: Arc<ServerStats>,
}

/// The running worker threads.
#[derive(Debug)]
pub struct WorkerPool {
    handles: Vec<JoinHandle<()>>,
}

impl WorkerPool {
    /// Starts `ctx.cfg.workers` threads named `neurosym-worker-<i>`.
    pub fn spawn(ctx: Arc<WorkerContext>) -> std::io::Result<Self> {
        let mut handles = Vec::with_capacity(ctx.cfg.workers);
        let cores = if ctx.cfg.pin_workers {
            affinity::allowed_cores()
        } else {
            Vec::new()
        };
        for i in 0..ctx.cfg.workers {
            let thread_ctx = ctx.clone();
            let core = (!cores.is_empty()).then(|| cores[i % cores.len()]);
            let spawned = std::thread::Builder::new()
                .name(format!("neurosym-worker-{i}"))
                .spawn(move || {
                    if let Some(core) = core {
                        match affinity::pin_current_thread(core) {
                            Ok(()) => debug!(worker = i, core, "worker pinned"),
                            Err(e) => warn!(worker = i, core, cause = %e, "cannot pin the worker; it runs unpinned"),
                        }
                    }
                    work(&thread_ctx)
                });
            match spawned {
                Ok(handle) => handles.push(handle),
                Err(e) => {
                    // Let the ones already started drain and exit.
                    ctx.queue.close();
                    WorkerPool { handles }.join();
                    return Err(e);
                }
            }
        }
        Ok(Self { handles })
    }

    /// Waits for every worker to exit (they do once the queue is closed and drained). Blocking.
    pub fn join(self) {
        for handle in self.handles {
            if handle.join().is_err() {
                error!("an inference worker panicked outside a batch");
            }
        }
    }
}

fn work(ctx: &WorkerContext) {
    while let Some(first) = ctx.queue.pop() {
        let catalog = ctx.registry.snapshot();
        let model = catalog.resolve(&first.model).cloned();
        let mut batch = vec![first];
        if let Some(model) = &model {
            ctx.queue.take_matching(
                &mut batch,
                ctx.cfg.max_batch,
                ctx.cfg.max_batch_wait(),
                |job| {
                    catalog
                        .resolve(&job.model)
                        .is_some_and(|m| Arc::ptr_eq(m, model))
                },
            );
        }
        let dequeued = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| match model {
            Some(model) => run_batch(ctx, &model, batch, dequeued),
            None => {
                for job in batch {
                    let err = ServeError::UnknownModel {
                        name: job.model.clone(),
                        available: catalog.names(),
                    };
                    job.responder.send_error(&err);
                }
            }
        }));
        if outcome.is_err() {
            error!("a batch panicked; its unanswered queries were answered `internal`");
        }
    }
}

/// A request that is ready for the forward.
struct Ready {
    responder: Responder,
    snapshot: Snapshot,
    prepared: PreparedRequest,
    queue_us: u64,
}

fn decode_and_prepare(
    ctx: &WorkerContext,
    model: &ServedModel,
    responder: &mut Responder,
) -> Result<(Snapshot, PreparedRequest), ServeError> {
    let snapshot = decode(responder.codec(), &responder.payload(), &ctx.cfg.limits)?;
    responder.set_request_id(&snapshot.request_id);
    validate(&snapshot, &ctx.cfg.limits)?;
    let prepared = prepare(&snapshot, model, &ctx.cfg)?;
    Ok((snapshot, prepared))
}

#[tracing::instrument(level = "debug", skip_all, fields(model = %model.name(), size = batch.len()))]
fn run_batch(ctx: &WorkerContext, model: &ServedModel, batch: Vec<Job>, dequeued: Instant) {
    let mut ready = Vec::with_capacity(batch.len());
    for job in batch {
        let mut responder = job.responder;
        let queue_us = micros(dequeued.saturating_duration_since(responder.arrived()));
        match decode_and_prepare(ctx, model, &mut responder) {
            Ok((snapshot, prepared)) => ready.push(Ready {
                responder,
                snapshot,
                prepared,
                queue_us,
            }),
            Err(err) => responder.send_error(&err),
        }
    }
    if ready.is_empty() {
        return;
    }
    let spec = model.predictor.spec();
    let jobs: Vec<PredictJob<'_>> = ready.iter().map(|r| r.prepared.job()).collect();
    let started = Instant::now();
    let result = model.predictor.predict_batch(&jobs);
    let inference_us = micros(started.elapsed());
    drop(jobs);
    match result {
        Ok(predictions) if predictions.len() == ready.len() => {
            ctx.stats.record_batch(ready.len(), inference_us);
            let batch_size = u32::try_from(ready.len()).unwrap_or(u32::MAX);
            for (r, prediction) in ready.into_iter().zip(predictions) {
                let timings = Timings {
                    queue_us: r.queue_us,
                    inference_us,
                    total_us: 0,
                    batch_size,
                };
                reply(r, &prediction, model, timings);
            }
        }
        result => {
            let cause = match result {
                Ok(p) => format!("{} predictions for {} jobs", p.len(), ready.len()),
                Err(e) => e.to_string(),
            };
            warn!(model = %spec.name, version = %spec.version, size = ready.len(), %cause, "batch forward failed; retrying each request alone");
            for r in ready {
                let started = Instant::now();
                let one = model
                    .predictor
                    .predict(&r.prepared.scene, r.prepared.options);
                let inference_us = micros(started.elapsed());
                match one {
                    Ok(prediction) => {
                        ctx.stats.record_batch(1, inference_us);
                        let timings = Timings {
                            queue_us: r.queue_us,
                            inference_us,
                            total_us: 0,
                            batch_size: 1,
                        };
                        reply(r, &prediction, model, timings);
                    }
                    Err(source) => {
                        let err = ServeError::Inference {
                            model: spec.name.clone(),
                            version: spec.version.clone(),
                            source: Box::new(source),
                        };
                        error!(model = %spec.name, version = %spec.version, cause = %err, "forward failed");
                        r.responder.send_error(&err);
                    }
                }
            }
        }
    }
}

fn reply(r: Ready, prediction: &Prediction, model: &ServedModel, timings: Timings) {
    let Ready {
        responder,
        snapshot,
        prepared,
        ..
    } = r;
    match forecast(
        &snapshot,
        prepared,
        prediction,
        model.predictor.spec(),
        timings,
    ) {
        Ok(forecast) => responder.send_forecast(forecast),
        Err(err) => {
            error!(model = %model.name(), cause = %err, "cannot build the forecast");
            responder.send_error(&err);
        }
    }
}

/// Pinning worker threads to cores (Linux `sched_{get,set}affinity`; elsewhere nothing).
mod affinity {
    /// The cores this process may run on, ascending (empty where unknown or unsupported).
    #[cfg(target_os = "linux")]
    #[allow(unsafe_code)]
    pub fn allowed_cores() -> Vec<usize> {
        // SAFETY: `set` is a plain bit set owned here; the call writes at most its size.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
                return Vec::new();
            }
            (0..libc::CPU_SETSIZE as usize)
                .filter(|&c| libc::CPU_ISSET(c, &set))
                .collect()
        }
    }

    /// Restricts the calling thread to `core`.
    #[cfg(target_os = "linux")]
    #[allow(unsafe_code)]
    pub fn pin_current_thread(core: usize) -> std::io::Result<()> {
        // SAFETY: as above; pid 0 is the calling thread.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(core, &mut set);
            if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
                return Err(std::io::Error::last_os_error());
            }
        }
        Ok(())
    }

    /// Not supported here: no cores known, so nothing is pinned.
    #[cfg(not(target_os = "linux"))]
    pub fn allowed_cores() -> Vec<usize> {
        Vec::new()
    }

    /// Not supported here.
    #[cfg(not(target_os = "linux"))]
    pub fn pin_current_thread(_core: usize) -> std::io::Result<()> {
        Err(std::io::Error::other("pinning is Linux-only"))
    }

    #[cfg(all(test, target_os = "linux"))]
    mod tests {
        use super::*;

        #[test]
        fn a_pinned_thread_runs_on_its_core_only() {
            let cores = allowed_cores();
            assert!(!cores.is_empty());
            let core = *cores.last().unwrap_or(&0);
            let seen =
                std::thread::spawn(move || pin_current_thread(core).map(|()| allowed_cores()))
                    .join()
                    .map_err(|_| "the thread panicked")
                    .and_then(|r| r.map_err(|_| "pinning failed"));
            assert_eq!(seen, Ok(vec![core]));
        }
    }
}
