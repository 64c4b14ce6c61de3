//! The service: [`run`] opens the zenoh session, loads the models, starts the workers and the
//! watcher, declares the queryables and the liveliness token, serves until `shutdown` fires,
//! then drains and tears everything down in order.
//!
//! # Queryables
//!
//! - `neurosym/v1/predict/*` and `neurosym/v1/replica/<zid>/predict/*`, both `complete`. One
//!   wildcard queryable per key space, routed by the key's model chunk, rather than one
//!   queryable per model: a zenoh session hands a query to *every* of its queryables whose key
//!   intersects it, so a per-model queryable next to a wildcard fallback would answer twice.
//!   With the wildcard, hot-loaded models need no declaration and unknown names get
//!   `unknown_model`. It is `complete` because this replica answers every model name
//!   definitively (a forecast or an error); replicas sharing the shared key are expected to serve
//!   the same models folder, and clients reach one particular replica through its replica key.
//! - `neurosym/v1/models` and `neurosym/v1/health`: not `complete`, so every replica answers.
//! - `neurosym/v1/stats/<zid>`: `complete` (only this replica has it).
//! - `neurosym/v1/qtc` (`complete`) and the `neurosym/v1/observe/*` subscriber: declared by
//!   [`QtcService`] (its own thread) and [`StreamService`] (its stream thread keeps the
//!   histories and queues the forecasts into the predict queue, for the same workers).
//!
//! The predict callback runs on a zenoh thread and only does constant-time checks (draining,
//! payload size, model name, queue room) before queueing; decoding and everything else happens
//! on the workers. Control queries are answered in the callback (a few µs of JSON).

use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, anyhow};
use neurosym_proto::{
    Codec, DecodeError, ENCODING_JSON, Health, HealthStatus, PROTOCOL_VERSION, keys,
};
use serde::Serialize;
use tokio::sync::{broadcast, mpsc};
use tracing::{info, warn};
use zenoh::Wait;
use zenoh::query::{Query, Queryable};

use crate::config::ServeConfig;
use crate::entry::Entry;
use crate::error::ServeError;
use crate::metrics::{Live, ModelInfo};
use crate::qtc::QtcService;
use crate::queue::{BatchQueue, PushError};
use crate::registry::ModelRegistry;
use crate::reply::{Responder, request_codec};
use crate::ros2::Ros2Service;
use crate::shutdown::Shutdown;
use crate::stats::ServerStats;
use crate::stream::StreamService;
use crate::watcher::Watcher;
use crate::worker::{Job, WorkerContext, WorkerPool};

/// Health turns `degraded` when the queue is at least this full.
const DEGRADED_QUEUE_FRACTION: f64 = 0.9;

/// Serves predictions over `zenoh` until `shutdown` completes, then drains and returns.
///
/// On shutdown: the liveliness token is withdrawn, new predict queries are answered
/// `shutting_down`, every query already queued is answered, the workers and the watcher stop,
/// the queryables are undeclared and the session is closed.
pub async fn run(
    cfg: ServeConfig,
    zenoh: zenoh::Config,
    shutdown: impl Future<Output = ()>,
) -> anyhow::Result<()> {
    cfg.validate().context("invalid service configuration")?;
    info!(config = %serde_json::to_string(&cfg).unwrap_or_default(), "effective configuration");
    let session = zenoh::open(zenoh)
        .await
        .map_err(|e| anyhow!("cannot open the zenoh session: {e}"))?;
    let result = serve(&session, Arc::new(cfg), shutdown).await;
    if let Err(e) = session.close().await {
        warn!(cause = %e, "closing the zenoh session failed");
    }
    info!("stopped");
    result
}

/// State shared by the queryable callbacks.
#[derive(Debug)]
struct Service {
    ctx: Arc<WorkerContext<Entry>>,
    zid: String,
    draining: AtomicBool,
    /// The QTC labeller (`neurosym/v1/qtc`).
    qtc: QtcService,
    /// The streaming mode (`neurosym/v1/observe/*`).
    streams: StreamService,
    /// The ROS 2 interface (off unless `ros2.enabled`).
    ros2: Ros2Service,
}

async fn serve(
    session: &zenoh::Session,
    cfg: Arc<ServeConfig>,
    shutdown: impl Future<Output = ()>,
) -> anyhow::Result<()> {
    let zid = session.zid().to_string();
    let stats = Arc::new(ServerStats::new());
    let registry = Arc::new(ModelRegistry::new(&cfg).context("cannot build the cv model")?);
    // The first scan runs before anything is declared, so the first query sees the models.
    let mut watcher = Watcher::new(
        cfg.models_dir.clone(),
        cfg.inference,
        registry.clone(),
        stats.clone(),
    );
    let watcher = tokio::task::spawn_blocking(move || {
        watcher.poll();
        watcher
    })
    .await
    .context("the first scan of the models folder panicked")?;
    let queue = Arc::new(BatchQueue::new(cfg.queue_capacity.get()));
    let qtc = QtcService::start(session, cfg.clone(), registry.clone()).await?;
    let streams = StreamService::start(session, cfg.clone(), queue.clone(), &zid).await?;
    let ros2 = Ros2Service::start(session, cfg.clone(), queue.clone(), stats.clone()).await?;
    let ctx = Arc::new(WorkerContext {
        cfg: cfg.clone(),
        queue,
        registry,
        stats,
    });
    let workers = WorkerPool::spawn(ctx.clone()).context("cannot start the inference workers")?;
    let service = Arc::new(Service {
        ctx: ctx.clone(),
        zid: zid.clone(),
        draining: AtomicBool::new(false),
        qtc,
        streams,
        ros2,
    });

    let declared = match declare(session, &service).await {
        Ok(declared) => declared,
        Err(e) => {
            ctx.queue.close();
            let _ = tokio::task::spawn_blocking(move || workers.join()).await;
            return Err(e);
        }
    };
    // The probe answers until the very end, so a draining replica reports `draining`.
    let probe = match cfg.probe_listen {
        Some(addr) => {
            let service = service.clone();
            match crate::probe::listen(addr, move || service.health()).await {
                Ok(probe) => Some(probe),
                Err(e) => {
                    // Dropping `declared` undeclares the queryables and the token.
                    ctx.queue.close();
                    let _ = tokio::task::spawn_blocking(move || workers.join()).await;
                    return Err(e);
                }
            }
        }
        None => None,
    };
    let metrics = match cfg.metrics_listen {
        Some(addr) => {
            let weak = Arc::downgrade(&service);
            // Weak: the metrics live in the service's stats, so a strong reference would
            // keep the service alive forever.
            ctx.stats.metrics().set_live(Arc::new(move || {
                weak.upgrade().map_or_else(Live::gone, |s| s.live())
            }));
            match crate::metrics_http::listen(addr, ctx.stats.clone()).await {
                Ok(task) => Some(task),
                Err(e) => {
                    ctx.queue.close();
                    if let Some(probe) = probe {
                        probe.abort();
                    }
                    let _ = tokio::task::spawn_blocking(move || workers.join()).await;
                    return Err(e);
                }
            }
        }
        None => None,
    };
    let (notify_shutdown, _) = broadcast::channel::<()>(1);
    let (tasks_done_tx, mut tasks_done) = mpsc::channel::<()>(1);
    {
        let listener = Shutdown::new(notify_shutdown.subscribe());
        let done = tasks_done_tx.clone();
        let interval = cfg.poll_interval();
        tokio::spawn(async move {
            watcher.run(interval, listener).await;
            drop(done);
        });
    }
    let catalog = ctx.registry.snapshot();
    info!(
        %zid,
        models = %catalog.names(),
        default = %catalog.default_target(),
        workers = cfg.workers.get(),
        "serving on {} and {}",
        keys::PREDICT_ANY,
        keys::replica_predict_any(&zid)
    );
    drop(catalog);

    shutdown.await;
    info!(
        queued = ctx.queue.len(),
        "shutting down: draining accepted requests"
    );
    let Declared { queryables, token } = declared;
    if let Err(e) = token.undeclare().await {
        warn!(cause = %e, "withdrawing the liveliness token failed");
    }
    service.draining.store(true, Ordering::SeqCst);
    // The stream thread queues what it received before the queue closes, so it is served too.
    service.streams.stop().await;
    service.ros2.stop().await;
    ctx.queue.close();
    service.qtc.drain();
    tokio::task::spawn_blocking(move || workers.join())
        .await
        .context("joining the workers panicked")?;
    service.qtc.stop().await;
    drop(notify_shutdown);
    drop(tasks_done_tx);
    let _ = tasks_done.recv().await;
    for queryable in queryables {
        if let Err(e) = queryable.undeclare().await {
            warn!(cause = %e, "undeclaring a queryable failed");
        }
    }
    if let Some(metrics) = metrics {
        metrics.abort();
        let _ = metrics.await;
    }
    if let Some(probe) = probe {
        // Wait for the cancelled task to drop its listener, so that once `serve` returns no
        // probe can be accepted (an aborted task is only dropped at its next poll).
        probe.abort();
        let _ = probe.await;
    }
    Ok(())
}

/// What `serve` undeclares on shutdown.
struct Declared {
    queryables: Vec<Queryable<()>>,
    token: zenoh::liveliness::LivelinessToken,
}

/// A queryable's handler.
type Handler = fn(&Service, Query);

async fn declare(session: &zenoh::Session, service: &Arc<Service>) -> anyhow::Result<Declared> {
    let zid = &service.zid;
    let on = |f: Handler| {
        let service = service.clone();
        move |query: Query| f(&service, query)
    };
    let err = |what: &str, e: zenoh::Error| anyhow!("cannot declare {what}: {e}");
    // Each key, whether its queryable is complete, and its handler.
    let handlers: [(String, bool, Handler); 5] = [
        (keys::PREDICT_ANY.to_owned(), true, Service::on_predict),
        (keys::replica_predict_any(zid), true, Service::on_predict),
        (keys::MODELS.to_owned(), false, Service::on_models),
        (keys::HEALTH.to_owned(), false, Service::on_health),
        (keys::stats(zid), true, Service::on_stats),
    ];
    let mut queryables = Vec::with_capacity(handlers.len());
    for (key, complete, handler) in handlers {
        queryables.push(
            session
                .declare_queryable(key.clone())
                .complete(complete)
                .callback(on(handler))
                .await
                .map_err(|e| err(&key, e))?,
        );
    }
    let alive = keys::alive(zid);
    let token = session
        .liveliness()
        .declare_token(alive.clone())
        .await
        .map_err(|e| err(&alive, e))?;
    Ok(Declared { queryables, token })
}

impl Service {
    fn on_predict(&self, query: Query) {
        let arrived = Instant::now();
        let ctx = &self.ctx;
        let size = query.payload().map_or(0, |p| p.len());
        let model = keys::model_from_predict_key(query.key_expr().as_str()).map(str::to_owned);
        let codec = request_codec(&query);
        let key = model
            .is_none()
            .then(|| query.key_expr().as_str().to_owned());
        let mut responder = Responder::new(query, codec, arrived, ctx.stats.clone());
        if self.draining.load(Ordering::SeqCst) {
            return responder.send_error(&ServeError::ShuttingDown);
        }
        let limit = ctx.cfg.limits.max_payload_bytes;
        if size > limit {
            return responder
                .send_error(&ServeError::Decode(DecodeError::TooLarge { size, limit }));
        }
        let Some(model) = model else {
            return responder.send_error(&ServeError::NoModelInKey {
                key: key.unwrap_or_default(),
            });
        };
        let catalog = ctx.registry.snapshot();
        match catalog.resolve(&model) {
            Some(served) => responder.set_model(served.name()),
            None => {
                return responder.send_error(&ServeError::UnknownModel {
                    name: model,
                    available: catalog.names(),
                });
            }
        }
        drop(catalog);
        let job = Job {
            request: Entry::Query(responder),
            model,
        };
        match ctx.queue.try_push(job) {
            Ok(()) => {}
            Err(PushError::Full(job)) => {
                job.request.refuse(ServeError::Overloaded {
                    capacity: ctx.queue.capacity(),
                });
            }
            Err(PushError::Closed(job)) => job.request.refuse(ServeError::ShuttingDown),
        }
    }

    fn on_models(&self, query: Query) {
        reply_json(
            &query,
            keys::MODELS,
            &self.ctx.registry.snapshot().model_list(),
        );
    }

    fn on_health(&self, query: Query) {
        reply_json(&query, keys::HEALTH, &self.health());
    }

    /// This replica's health: `draining` once shutdown began, `degraded` with a rejected model
    /// file or a nearly full queue, else `ok`.
    fn health(&self) -> Health {
        let ctx = &self.ctx;
        let catalog = ctx.registry.snapshot();
        let (depth, capacity) = (ctx.queue.len(), ctx.queue.capacity());
        let status = if self.draining.load(Ordering::SeqCst) {
            HealthStatus::Draining
        } else if catalog.has_rejections()
            || depth as f64 >= DEGRADED_QUEUE_FRACTION * capacity as f64
        {
            HealthStatus::Degraded
        } else {
            HealthStatus::Ok
        };
        let to_u32 = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        Health {
            version: PROTOCOL_VERSION,
            status,
            zid: self.zid.clone(),
            uptime_s: ctx.stats.uptime_s(),
            models: to_u32(catalog.len()),
            queue_depth: to_u32(depth),
            queue_capacity: to_u32(capacity),
            workers: to_u32(ctx.cfg.workers.get()),
        }
    }

    /// What a metrics scrape reads: queue, health and loaded models, now.
    fn live(&self) -> Live {
        let health = self.health();
        let models = self
            .ctx
            .registry
            .snapshot()
            .model_list()
            .models
            .into_iter()
            .map(|m| ModelInfo {
                name: m.name,
                version: m.version,
                architecture: m.architecture,
            })
            .collect();
        Live {
            queue_depth: health.queue_depth as usize,
            queue_capacity: health.queue_capacity as usize,
            status: health.status,
            models,
        }
    }

    fn on_stats(&self, query: Query) {
        let ctx = &self.ctx;
        let mut reply = ctx.stats.reply(
            &self.zid,
            ctx.queue.len(),
            ctx.queue.capacity(),
            ctx.registry.snapshot().model_refs(),
        );
        reply.qtc = self.qtc.stats();
        reply.streams = self.streams.stats();
        reply.ros2 = self.ros2.stats();
        reply_json(&query, &keys::stats(&self.zid), &reply);
    }
}

/// Answers a control query with a JSON body on `key` (an error reply if it cannot be encoded).
fn reply_json<T: Serialize>(query: &Query, key: &str, value: &T) {
    let sent = match Codec::Json.encode(value) {
        Ok(bytes) => query.reply(key, bytes).encoding(ENCODING_JSON).wait(),
        Err(e) => {
            let err = ServeError::Encode(e);
            let body = serde_json::to_vec(&crate::reply::error_reply(&err, "")).unwrap_or_default();
            query.reply_err(body).encoding(ENCODING_JSON).wait()
        }
    };
    if let Err(e) = sent {
        warn!(cause = %e, key, "sending a control reply failed");
    }
}
