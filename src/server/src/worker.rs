//! Inference workers: dedicated OS threads (never tokio tasks) that take batches from the
//! queue, run one forward per batch, and hand each request its answer.
//!
//! Per batch, a worker loads the registry once and keeps that snapshot for the whole batch: the
//! batch is the oldest queued request plus every queued request that resolves to the same model
//! in that snapshot (up to `max_batch`). Each request is decoded, validated and prepared on the
//! worker; the ones that fail get their error at once, and so does a request whose
//! `options.deadline_ms` (counted from its arrival) will have passed by the time a forward as
//! long as this worker's previous one ends (`deadline_exceeded`, no forward: under overload a
//! forward of a full batch takes long enough for requests to expire during it); the rest share
//! one `predict_batch`. If the
//! batch forward fails, each request is retried alone so one bad scene cannot fail the others.
//!
//! The worker knows no transport: a queued [`Job`] carries a [`Request`], which gives the
//! snapshot and takes the answer, a `Result<Forecast, ServeError>` ([`Request::answer`]). The
//! server's requests are [`Entry`](crate::entry::Entry): a zenoh query
//! ([`Responder`](crate::reply::Responder), which decodes its payload here and sends the answer)
//! or a stream's due forecast (which publishes it); the tests here use a channel.
//! While another worker waits for work, a batch's forward may use its core too
//! ([`Predictor::predict_batch_wide`](neurosym_nets::predictor::Predictor::predict_batch_wide): a
//! single large scene's decoder rows split over two threads, the same forecast bit for bit).
//! A panic is caught per batch: the worker lives on, and a `Responder` dropped unanswered by the
//! unwinding answers `internal` itself.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use neurosym_nets::predictor::{PredictJob, Prediction};
use neurosym_proto::{Forecast, Snapshot, Timings};
use tracing::{debug, error, warn};

use crate::config::{Limits, ServeConfig};
use crate::error::ServeError;
use crate::forecast::forecast;
use crate::prepare::{PreparedRequest, prepare, validate};
use crate::queue::BatchQueue;
use crate::registry::{ModelRegistry, ServedModel};
use crate::stats::{ServerStats, micros};

/// A queued forecast request as the worker sees it, whatever entry point brought it (a predict
/// query, a stream frame).
pub trait Request: Send + 'static {
    /// The snapshot to forecast: decoded from the payload under `limits` (a query), or the one
    /// the entry point built (a stream). Called once.
    fn snapshot(&mut self, limits: &Limits) -> Result<Snapshot, ServeError>;
    /// When the request arrived (its queue time is measured from here).
    fn arrived(&self) -> Instant;
    /// Takes the request's one answer; `request_id` is the snapshot's (`""` when it did not
    /// decode), for error replies.
    fn answer(self, request_id: &str, result: Result<Forecast, ServeError>);
}

/// One accepted predict request.
#[derive(Debug)]
pub struct Job<R> {
    /// The request, which takes the answer.
    pub request: R,
    /// The model name in the query's key (a name or `default`), resolved per batch.
    pub model: String,
}

/// What every worker shares.
#[derive(Debug)]
pub struct WorkerContext<R> {
    /// The service configuration.
    pub cfg: Arc<ServeConfig>,
    /// The job queue.
    pub queue: Arc<BatchQueue<Job<R>>>,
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
    pub fn spawn<R: Request>(ctx: Arc<WorkerContext<R>>) -> std::io::Result<Self> {
        let workers = ctx.cfg.workers.get();
        let mut handles = Vec::with_capacity(workers);
        // workers waiting for a job: a batch may borrow their cores (`run_batch`)
        let idle = Arc::new(AtomicUsize::new(0));
        let cores = if ctx.cfg.pin_workers {
            affinity::allowed_cores()
        } else {
            Vec::new()
        };
        for i in 0..workers {
            let thread_ctx = ctx.clone();
            let thread_idle = idle.clone();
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
                    work(&thread_ctx, &thread_idle)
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

fn work<R: Request>(ctx: &WorkerContext<R>, idle: &AtomicUsize) {
    // How long this worker's last forward took: the time a request still needs once taken.
    let mut last_forward = Duration::ZERO;
    loop {
        idle.fetch_add(1, Ordering::Relaxed);
        let popped = ctx.queue.pop();
        idle.fetch_sub(1, Ordering::Relaxed);
        let Some(first) = popped else { break };
        let catalog = ctx.registry.snapshot();
        let model = catalog.resolve(&first.model).cloned();
        let mut batch = vec![first];
        if let Some(model) = &model {
            ctx.queue.take_matching(
                &mut batch,
                ctx.cfg.max_batch.get(),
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
            Some(model) => {
                // a worker waiting for work leaves its core to this batch's forward
                let threads = if idle.load(Ordering::Relaxed) > 0 {
                    2
                } else {
                    1
                };
                let timing = BatchTiming {
                    dequeued,
                    expected_forward: last_forward,
                    threads,
                };
                run_batch(&ctx.cfg, &ctx.stats, &model, batch, timing)
            }
            None => {
                for job in batch {
                    let err = ServeError::UnknownModel {
                        name: job.model,
                        available: catalog.names(),
                    };
                    job.request.answer("", Err(err));
                }
                None
            }
        }));
        match outcome {
            Ok(Some(forward)) => last_forward = forward,
            Ok(None) => {}
            Err(_) => error!("a batch panicked; its unanswered queries were answered `internal`"),
        }
    }
}

/// A request that is ready for the forward.
struct Ready<R> {
    request: R,
    snapshot: Snapshot,
    prepared: PreparedRequest,
    queue_us: u64,
}

impl<R: Request> Ready<R> {
    /// Builds the forecast of `prediction` and hands it (or the error) to the request.
    fn answer(self, prediction: &Prediction, model: &ServedModel, timings: Timings) {
        let Ready {
            request,
            snapshot,
            prepared,
            ..
        } = self;
        let result = forecast(
            &snapshot,
            prepared,
            prediction,
            model.predictor.spec(),
            timings,
        );
        if let Err(err) = &result {
            error!(model = %model.name(), cause = %err, "cannot build the forecast");
        }
        request.answer(&snapshot.request_id, result);
    }
}

/// `deadline_exceeded` when `snapshot`'s deadline, counted from `arrived`, is not after
/// `now + forward` (the time its forward pass is expected to take).
fn check_deadline(
    snapshot: &Snapshot,
    arrived: Instant,
    now: Instant,
    forward: Duration,
) -> Result<(), ServeError> {
    let Some(deadline_ms) = snapshot.options.deadline_ms else {
        return Ok(());
    };
    let waited = now.saturating_duration_since(arrived);
    if (waited + forward).as_millis() < u128::from(deadline_ms) {
        return Ok(());
    }
    let ms = |d: Duration| u64::try_from(d.as_millis()).unwrap_or(u64::MAX);
    Err(ServeError::DeadlineExceeded {
        deadline_ms,
        waited_ms: ms(waited),
        forward_ms: ms(forward),
    })
}

fn decode_and_prepare<R: Request>(
    cfg: &ServeConfig,
    model: &ServedModel,
    request: &mut R,
    forward: Duration,
) -> Result<(Snapshot, PreparedRequest), (String, ServeError)> {
    let snapshot = request
        .snapshot(&cfg.limits)
        .map_err(|e| (String::new(), e))?;
    let checked = check_deadline(&snapshot, request.arrived(), Instant::now(), forward)
        .and_then(|()| validate(&snapshot, &cfg.limits))
        .and_then(|()| prepare(&snapshot, model, cfg));
    match checked {
        Ok(prepared) => Ok((snapshot, prepared)),
        Err(e) => Err((snapshot.request_id, e)),
    }
}

/// When a batch was taken and what its forward may use.
#[derive(Debug, Clone, Copy)]
struct BatchTiming {
    /// When the batch left the queue.
    dequeued: Instant,
    /// How long this worker's last forward took (the deadline check's estimate).
    expected_forward: Duration,
    /// Threads the forward may use ([`neurosym_nets::predictor::Predictor::predict_batch_wide`]).
    threads: usize,
}

#[tracing::instrument(level = "debug", skip_all, fields(model = %model.name(), size = batch.len()))]
fn run_batch<R: Request>(
    cfg: &ServeConfig,
    stats: &ServerStats,
    model: &ServedModel,
    batch: Vec<Job<R>>,
    timing: BatchTiming,
) -> Option<Duration> {
    let BatchTiming {
        dequeued,
        expected_forward,
        threads,
    } = timing;
    let mut ready = Vec::with_capacity(batch.len());
    for Job { mut request, .. } in batch {
        let queue_us = micros(dequeued.saturating_duration_since(request.arrived()));
        let prepared = decode_and_prepare(cfg, model, &mut request, expected_forward);
        match prepared {
            Ok((snapshot, prepared)) => ready.push(Ready {
                request,
                snapshot,
                prepared,
                queue_us,
            }),
            Err((request_id, err)) => request.answer(&request_id, Err(err)),
        }
    }
    if ready.is_empty() {
        return None;
    }
    let spec = model.predictor.spec();
    let jobs: Vec<PredictJob<'_>> = ready.iter().map(|r| r.prepared.job()).collect();
    let started = Instant::now();
    let result = model.predictor.predict_batch_wide(&jobs, threads);
    let forward = started.elapsed();
    let inference_us = micros(forward);
    drop(jobs);
    match result {
        Ok(predictions) if predictions.len() == ready.len() => {
            stats.record_batch(model.name(), ready.len(), inference_us);
            let batch_size = u32::try_from(ready.len()).unwrap_or(u32::MAX);
            for (r, prediction) in ready.into_iter().zip(predictions) {
                let timings = Timings {
                    queue_us: r.queue_us,
                    inference_us,
                    total_us: 0,
                    batch_size,
                };
                r.answer(&prediction, model, timings);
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
                        stats.record_batch(model.name(), 1, inference_us);
                        let timings = Timings {
                            queue_us: r.queue_us,
                            inference_us,
                            total_us: 0,
                            batch_size: 1,
                        };
                        r.answer(&prediction, model, timings);
                    }
                    Err(source) => {
                        let err = ServeError::Inference {
                            model: spec.name.clone(),
                            version: spec.version.clone(),
                            source: Box::new(source),
                        };
                        error!(model = %spec.name, version = %spec.version, cause = %err, "forward failed");
                        r.request.answer(&r.snapshot.request_id, Err(err));
                    }
                }
            }
        }
    }
    Some(forward)
}

#[cfg(test)]
mod tests {
    //! The batch pipeline without zenoh: requests are channel ends, models are wrapped `cv`s.

    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::mpsc;

    use neurosym_nets::predictor::{
        CvPredictor, ModelSpec, PredictOptions, Predictor, PreparedScene,
    };
    use neurosym_proto::{AgentTrack, ErrorCode, StampedPoint};

    use neurosym_proto::Codec;

    use super::*;
    use crate::prepare::decode;
    use crate::reply::error_code;

    type Answer = (String, Result<Forecast, ServeError>);

    /// A request whose answer goes down a channel.
    struct ChannelRequest {
        payload: Vec<u8>,
        arrived: Instant,
        answers: mpsc::Sender<Answer>,
    }

    impl Request for ChannelRequest {
        fn snapshot(&mut self, limits: &Limits) -> Result<Snapshot, ServeError> {
            decode(Codec::Json, &self.payload, limits)
        }
        fn arrived(&self) -> Instant {
            self.arrived
        }
        fn answer(self, request_id: &str, result: Result<Forecast, ServeError>) {
            let _ = self.answers.send((request_id.to_string(), result));
        }
    }

    /// `cv` that fails every batch of more than one scene, and every scene of `poison_agents`
    /// agents; counts its calls.
    struct FlakyPredictor {
        cv: CvPredictor,
        poison_agents: usize,
        calls: AtomicUsize,
    }

    impl Predictor for FlakyPredictor {
        fn spec(&self) -> &ModelSpec {
            self.cv.spec()
        }
        fn predict_batch(&self, jobs: &[PredictJob<'_>]) -> neurosym_nets::Result<Vec<Prediction>> {
            self.calls.fetch_add(1, Ordering::SeqCst);
            if jobs.len() > 1 {
                return Err(neurosym_nets::Error::Input("batches fail here".into()));
            }
            if jobs
                .iter()
                .any(|j| j.scene.num_agents == self.poison_agents)
            {
                return Err(neurosym_nets::Error::Input("poisoned scene".into()));
            }
            self.cv.predict_batch(jobs)
        }
        fn predict(
            &self,
            scene: &PreparedScene,
            options: PredictOptions,
        ) -> neurosym_nets::Result<Prediction> {
            self.predict_batch(&[PredictJob { scene, options }])?
                .pop()
                .ok_or_else(|| neurosym_nets::Error::Input("no result".into()))
        }
    }

    fn cfg() -> ServeConfig {
        ServeConfig::default()
    }

    fn cv(cfg: &ServeConfig) -> CvPredictor {
        CvPredictor::new(cfg.cv.time_step, cfg.cv.obs_len, cfg.cv.horizon)
    }

    fn served(predictor: impl Predictor + 'static) -> ServedModel {
        ServedModel::new(Arc::new(predictor), None, serde_json::Value::Null).expect("qtc labeller")
    }

    /// A JSON snapshot `id` of `agents` walkers, 8 points 0.4 s apart.
    fn scene(id: &str, agents: usize) -> Vec<u8> {
        Codec::Json
            .encode(&snapshot(id, agents))
            .expect("a snapshot encodes")
    }

    /// The snapshot of [`scene`].
    fn snapshot(id: &str, agents: usize) -> Snapshot {
        let agents = (0..agents)
            .map(|a| AgentTrack {
                id: format!("p{a}"),
                kind: Default::default(),
                history: (0..8)
                    .map(|i| StampedPoint {
                        t: 10.0 - (7 - i) as f64 * 0.4,
                        x: i as f64 * 0.5,
                        y: a as f64,
                    })
                    .collect(),
            })
            .collect();
        Snapshot::new(id, 10.0, "map", agents)
    }

    /// Runs one batch of `payloads` through `model`; the answers, in request order.
    fn run(model: &ServedModel, payloads: Vec<Vec<u8>>) -> Vec<Answer> {
        let cfg = cfg();
        let stats = ServerStats::new();
        let (tx, rx) = mpsc::channel();
        let batch = payloads
            .into_iter()
            .map(|payload| Job {
                request: ChannelRequest {
                    payload,
                    arrived: Instant::now(),
                    answers: tx.clone(),
                },
                model: "m".into(),
            })
            .collect();
        let timing = BatchTiming {
            dequeued: Instant::now(),
            expected_forward: Duration::ZERO,
            threads: 1,
        };
        run_batch(&cfg, &stats, model, batch, timing);
        drop(tx);
        rx.iter().collect()
    }

    fn codes(answers: &[Answer]) -> Vec<Option<ErrorCode>> {
        answers
            .iter()
            .map(|(_, r)| r.as_ref().err().map(error_code))
            .collect()
    }

    #[test]
    fn a_batch_answers_every_request_with_its_forecast() {
        let model = served(cv(&cfg()));
        let answers = run(&model, vec![scene("a", 2), scene("b", 3)]);
        assert_eq!(answers.len(), 2);
        for ((id, result), (want_id, agents)) in answers.iter().zip([("a", 2), ("b", 3)]) {
            assert_eq!(id, want_id);
            let forecast = result.as_ref().expect("a forecast");
            assert_eq!(forecast.request_id, *want_id);
            assert_eq!(forecast.agents.len(), agents);
            assert_eq!(forecast.timings.batch_size, 2);
        }
    }

    #[test]
    fn a_bad_request_is_answered_alone_and_the_rest_are_served() {
        let model = served(cv(&cfg()));
        let answers = run(&model, vec![b"{not json".to_vec(), scene("ok", 2)]);
        // Errors are answered during decoding, before the forward.
        assert_eq!(codes(&answers), vec![Some(ErrorCode::BadRequest), None]);
        assert_eq!(
            answers[0].0, "",
            "no request id before the snapshot decodes"
        );
        assert_eq!(answers[1].0, "ok");
    }

    #[test]
    fn a_request_past_its_deadline_is_answered_without_a_forward() {
        let cfg = cfg();
        let counting = Arc::new(FlakyPredictor {
            cv: cv(&cfg),
            poison_agents: usize::MAX,
            calls: AtomicUsize::new(0),
        });
        let model = ServedModel::new(counting.clone(), None, serde_json::Value::Null).expect("qtc");
        let with_deadline = |id: &str, ms: u64| {
            let mut s = snapshot(id, 2);
            s.options.deadline_ms = Some(ms);
            Codec::Json.encode(&s).expect("a snapshot encodes")
        };
        let answers = run(
            &model,
            vec![with_deadline("late", 0), with_deadline("on-time", 60_000)],
        );
        assert_eq!(
            codes(&answers),
            vec![Some(ErrorCode::DeadlineExceeded), None]
        );
        assert_eq!(answers[0].0, "late", "decoded: the id is echoed");
        assert_eq!(
            counting.calls.load(Ordering::SeqCst),
            1,
            "one forward, of the request on time"
        );
        let (now, ms) = (Instant::now(), Duration::from_millis);
        let mut s = snapshot("x", 1);
        assert!(check_deadline(&s, now, now, ms(9)).is_ok(), "no deadline");
        s.options.deadline_ms = Some(5);
        assert!(check_deadline(&s, now, now + ms(4), Duration::ZERO).is_ok());
        assert!(check_deadline(&s, now, now + ms(5), Duration::ZERO).is_err());
        // A forward as long as the last one would end past the deadline: not run.
        assert!(check_deadline(&s, now, now + ms(2), ms(3)).is_err());
        assert!(check_deadline(&s, now, now + ms(2), ms(2)).is_ok());
    }

    #[test]
    fn a_failed_batch_forward_retries_each_request_alone() {
        let cfg = cfg();
        let flaky = FlakyPredictor {
            cv: cv(&cfg),
            poison_agents: usize::MAX,
            calls: AtomicUsize::new(0),
        };
        let model = served(flaky);
        let answers = run(&model, vec![scene("a", 2), scene("b", 3), scene("c", 4)]);
        assert_eq!(codes(&answers), vec![None, None, None]);
        for (_, result) in &answers {
            let forecast = result.as_ref().expect("a forecast");
            assert_eq!(forecast.timings.batch_size, 1, "served alone");
        }
    }

    #[test]
    fn a_scene_that_fails_alone_gets_inference_and_the_others_are_served() {
        let cfg = cfg();
        let flaky = Arc::new(FlakyPredictor {
            cv: cv(&cfg),
            poison_agents: 3,
            calls: AtomicUsize::new(0),
        });
        let model = ServedModel::new(flaky.clone(), None, serde_json::Value::Null).expect("qtc");
        let answers = run(&model, vec![scene("a", 2), scene("bad", 3), scene("c", 4)]);
        assert_eq!(codes(&answers), vec![None, Some(ErrorCode::Internal), None]);
        let (id, result) = &answers[1];
        assert_eq!(id, "bad", "the error echoes the request id");
        assert!(
            matches!(result, Err(ServeError::Inference { model, .. }) if model == "cv"),
            "{result:?}"
        );
        // One batch forward, then one per request.
        assert_eq!(flaky.calls.load(Ordering::SeqCst), 4);
    }

    #[test]
    fn workers_answer_unknown_models_and_drain_a_closed_queue() {
        let cfg = Arc::new(cfg());
        let ctx = Arc::new(WorkerContext {
            cfg: cfg.clone(),
            queue: Arc::new(BatchQueue::new(8)),
            registry: Arc::new(ModelRegistry::new(&cfg).expect("cv")),
            stats: Arc::new(ServerStats::new()),
        });
        let (tx, rx) = mpsc::channel();
        for (model, id) in [("cv", "one"), ("nope", "two"), ("default", "three")] {
            let request = ChannelRequest {
                payload: scene(id, 2),
                arrived: Instant::now(),
                answers: tx.clone(),
            };
            let job = Job {
                request,
                model: model.into(),
            };
            assert!(ctx.queue.try_push(job).is_ok());
        }
        drop(tx);
        ctx.queue.close();
        WorkerPool::spawn(ctx).expect("workers start").join();
        let mut answers: Vec<(String, Option<ErrorCode>)> = rx
            .iter()
            .map(|(id, r)| {
                let id = match &r {
                    Ok(f) => f.request_id.clone(),
                    Err(_) => id,
                };
                (id, r.err().map(|e| error_code(&e)))
            })
            .collect();
        answers.sort_by(|a, b| a.0.cmp(&b.0));
        assert_eq!(
            answers,
            vec![
                // Not decoded: resolving the model comes first.
                (String::new(), Some(ErrorCode::UnknownModel)),
                ("one".into(), None),
                ("three".into(), None),
            ]
        );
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
