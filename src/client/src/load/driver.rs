//! The two ways a load run drives the service: open loop (queries at a fixed rate on a fixed
//! timeline, never waiting for replies) and closed loop (C requesters, each sending its next
//! query when the previous one is answered).
//!
//! Both stop at the request limit or the duration, whichever comes first, then wait a bounded
//! time for the replies still out; those that never come are counted `lost`.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

use neurosym_proto::{Horizon, Snapshot};
use tokio::task::JoinSet;
use tracing::warn;

use super::recorder::Recorder;
use super::schedule::{Schedule, pace};
use crate::client::Client;

/// How queries are issued.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// A fixed arrival rate, queries per second; latency from each query's intended time.
    Open {
        /// Queries per second.
        rate: f64,
    },
    /// A fixed number of requesters, each with one query in flight.
    Closed {
        /// Requesters.
        concurrency: u32,
    },
}

/// What to send and for how long.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Model name queried.
    pub model: String,
    /// Samples K per agent (`None`: the server's default).
    pub samples: Option<u32>,
    /// Horizon in steps (`None`: the model's).
    pub horizon: Option<u32>,
    /// Per-person modes K (`None`: none).
    pub modes: Option<u32>,
    /// Joint draws M of the modes (`None`: the server's).
    pub draws: Option<u32>,
    /// Seed put in every request, so that every forecast is reproducible.
    pub seed: u64,
    /// Most queries to send.
    pub requests: u64,
    /// Longest time to send for.
    pub duration: Duration,
    /// How long to wait for outstanding replies after the last send.
    pub drain: Duration,
}

impl Plan {
    /// Query `i`: scene `i mod len` with this plan's options and request id `load-<i>`.
    pub fn request(&self, scenes: &[Snapshot], i: u64) -> Option<Snapshot> {
        let n = scenes.len() as u64;
        let mut snapshot = scenes.get(usize::try_from(i % n.max(1)).ok()?)?.clone();
        snapshot.request_id = format!("load-{i}");
        snapshot.options.samples = self.samples;
        snapshot.options.horizon = self.horizon.map(Horizon::Steps);
        snapshot.options.seed = Some(self.seed);
        snapshot.options.modes = self.modes;
        snapshot.options.draws = self.draws;
        Some(snapshot)
    }
}

/// What a drive saw.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Counts and latencies.
    pub recorder: Recorder,
    /// From the first send to the last reply (or the give-up).
    pub elapsed: Duration,
}

/// State shared by the requests of one drive.
#[derive(Debug, Default)]
struct Tally {
    rec: Mutex<(Recorder, Option<Instant>)>,
    in_flight: AtomicU64,
}

impl Tally {
    fn lock(&self) -> MutexGuard<'_, (Recorder, Option<Instant>)> {
        self.rec.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Sends `snapshot` and records its outcome, latency counted from `since`.
    async fn query(&self, client: &Client, model: &str, snapshot: Snapshot, since: Instant) {
        let mut attempts = 0;
        let result = client
            .predict_counting(&snapshot, model, &mut attempts)
            .await;
        let now = Instant::now();
        {
            let mut guard = self.lock();
            guard.0.record_attempts(attempts);
            match result {
                Ok(_) => guard.0.record_ok(now - since),
                Err(e) => guard.0.record_error(&e),
            }
            guard.1 = Some(guard.1.map_or(now, |t| t.max(now)));
        }
        self.in_flight.fetch_sub(1, Ordering::SeqCst);
    }

    /// Waits until no query is out or `deadline`, then closes the books.
    async fn finish(&self, start: Instant, deadline: Instant) -> Outcome {
        while self.in_flight.load(Ordering::SeqCst) > 0 && Instant::now() < deadline {
            tokio::time::sleep(Duration::from_millis(2)).await;
        }
        let lost = self.in_flight.load(Ordering::SeqCst);
        let guard = self.lock();
        let mut recorder = guard.0.clone();
        recorder.record_lost(lost);
        let end = match guard.1 {
            Some(last) if lost == 0 => last,
            _ => Instant::now(),
        };
        Outcome {
            recorder,
            elapsed: end.saturating_duration_since(start),
        }
    }
}

/// Runs one drive of `plan` over `scenes` (which must not be empty) with `client`.
pub async fn run(
    client: &Client,
    scenes: Arc<Vec<Snapshot>>,
    plan: &Plan,
    drive: Drive,
) -> Outcome {
    match drive {
        Drive::Open { rate } => open_loop(client, scenes, plan, rate).await,
        Drive::Closed { concurrency } => closed_loop(client, scenes, plan, concurrency).await,
    }
}

async fn open_loop(client: &Client, scenes: Arc<Vec<Snapshot>>, plan: &Plan, rate: f64) -> Outcome {
    let tally = Arc::new(Tally::default());
    let handle = tokio::runtime::Handle::current();
    let start = Instant::now();
    let schedule = Schedule::new(start, rate);
    let until = start + plan.duration;
    let pacer = {
        let (tally, client, plan) = (tally.clone(), client.clone(), plan.clone());
        move || {
            pace(&schedule, plan.requests, until, |i, due| {
                let Some(snapshot) = plan.request(&scenes, i) else {
                    return;
                };
                tally.in_flight.fetch_add(1, Ordering::SeqCst);
                tally.lock().0.record_sent(Some(Instant::now() - due));
                let (tally, client, model) = (tally.clone(), client.clone(), plan.model.clone());
                // Handed off at once: the pacer never waits for a reply.
                handle.spawn(async move { tally.query(&client, &model, snapshot, due).await });
            })
        }
    };
    if let Err(e) = tokio::task::spawn_blocking(pacer).await {
        warn!(cause = %e, "the open-loop pacer panicked");
    }
    tally.finish(start, Instant::now() + plan.drain).await
}

async fn closed_loop(
    client: &Client,
    scenes: Arc<Vec<Snapshot>>,
    plan: &Plan,
    concurrency: u32,
) -> Outcome {
    let tally = Arc::new(Tally::default());
    let next = Arc::new(AtomicU64::new(0));
    let start = Instant::now();
    let until = start + plan.duration;
    let mut tasks = JoinSet::new();
    for _ in 0..concurrency.max(1) {
        let (tally, client, plan, scenes, next) = (
            tally.clone(),
            client.clone(),
            plan.clone(),
            scenes.clone(),
            next.clone(),
        );
        tasks.spawn(async move {
            while Instant::now() < until {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(snapshot) = (i < plan.requests)
                    .then(|| plan.request(&scenes, i))
                    .flatten()
                else {
                    break;
                };
                tally.in_flight.fetch_add(1, Ordering::SeqCst);
                tally.lock().0.record_sent(None);
                tally
                    .query(&client, &plan.model, snapshot, Instant::now())
                    .await;
            }
        });
    }
    let deadline = until + plan.drain;
    let wait = tokio::time::Instant::from_std(deadline);
    while let Ok(Some(joined)) = tokio::time::timeout_at(wait, tasks.join_next()).await {
        if let Err(e) = joined {
            warn!(cause = %e, "a load requester failed");
        }
    }
    // Requesters still waiting past the deadline have a query out that never came back.
    tasks.abort_all();
    tally.finish(start, Instant::now()).await
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::load::scene::synthetic_scenes;

    #[test]
    fn requests_cycle_through_scenes_with_the_plan_options() {
        let scenes = synthetic_scenes(2, 3, 4);
        let plan = Plan {
            model: "cv".into(),
            samples: Some(5),
            horizon: Some(8),
            modes: Some(6),
            draws: Some(50),
            seed: 11,
            requests: 10,
            duration: Duration::from_secs(1),
            drain: Duration::from_secs(1),
        };
        let r = plan.request(&scenes, 6).expect("a request");
        assert_eq!(r.request_id, "load-6");
        assert_eq!(r.agents, scenes[2].agents);
        assert_eq!(r.options.samples, Some(5));
        assert_eq!(r.options.horizon, Some(Horizon::Steps(8)));
        assert_eq!(r.options.seed, Some(11));
        assert_eq!((r.options.modes, r.options.draws), (Some(6), Some(50)));
        assert!(plan.request(&[], 0).is_none());
    }
}
