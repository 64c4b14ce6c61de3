//! The load tester's drives against an in-process server running `cv` (short, bounded runs),
//! and its error accounting against a replica that never answers.

#![allow(clippy::unwrap_used)]

mod support;

use std::time::Duration;

use neurosym_client::ClientOptions;
use neurosym_client::load::driver::{Drive, Plan};
use neurosym_client::load::scene::synthetic_scenes;
use neurosym_client::load::{LoadConfig, run_load};
use neurosym_proto::keys;
use support::{client_for, start_cv_server, within};
use zenoh::query::Query;

type TestResult = anyhow::Result<()>;

fn config(drive: Drive, requests: u64, duration: Duration, warmup: Duration) -> LoadConfig {
    LoadConfig {
        drive,
        plan: Plan {
            model: "cv".into(),
            samples: Some(5),
            horizon: Some(8),
            modes: None,
            draws: None,
            seed: 3,
            requests,
            duration,
            drain: Duration::from_secs(3),
        },
        warmup,
        scenes: synthetic_scenes(4, 3, 8),
        scenes_desc: "8 synthetic scenes of 4 agents".into(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn open_loop_sends_on_schedule_and_reports_the_run() -> TestResult {
    let server = start_cv_server().await?;
    let client = client_for(&[&server.endpoint], ClientOptions::default(), 1).await?;
    let cfg = config(
        Drive::Open { rate: 100.0 },
        u64::MAX,
        Duration::from_secs(1),
        Duration::from_millis(200),
    );
    let report = within("the load run", run_load(&client, cfg)).await??;
    // 100/s for 1 s: exactly 100 intended send times fall in the run.
    assert_eq!(report.sent, 100);
    assert_eq!(report.ok, 100, "{report:?}");
    assert!(report.errors.is_empty(), "{:?}", report.errors);
    assert_eq!(report.latency_us.count, 100);
    assert!(report.latency_us.p50 > 0 && report.latency_us.p50 <= report.latency_us.max);
    assert!(report.send_lag_us.is_some());
    assert!(
        (50.0..=110.0).contains(&report.throughput_per_s),
        "{}",
        report.throughput_per_s
    );
    // The server saw exactly the measured queries: the warm-up ones are before "before".
    let server_side = report.server.expect("stats before and after");
    assert_eq!(server_side.replicas.len(), 1);
    assert_eq!(server_side.requests.ok, 100);
    assert!(server_side.batches >= 1 && server_side.mean_batch_size >= 1.0);
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn closed_loop_stops_at_the_request_limit() -> TestResult {
    let server = start_cv_server().await?;
    let client = client_for(&[&server.endpoint], ClientOptions::default(), 1).await?;
    let cfg = config(
        Drive::Closed { concurrency: 3 },
        40,
        Duration::from_secs(10),
        Duration::ZERO,
    );
    let report = within("the load run", run_load(&client, cfg)).await??;
    assert_eq!((report.sent, report.ok), (40, 40), "{report:?}");
    assert!(report.send_lag_us.is_none());
    assert_eq!(report.server.map(|s| s.requests.ok), Some(40));
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stalled_replica_shows_up_as_timeouts() -> TestResult {
    support::init_logs();
    // A "replica" that takes every query and never answers it.
    let endpoint = support::free_endpoint()?;
    let session = support::listening_session(&endpoint).await?;
    let held = std::sync::Arc::new(std::sync::Mutex::new(Vec::<Query>::new()));
    let keep = held.clone();
    session
        .declare_queryable(keys::replica_predict_any("stalled"))
        .complete(true)
        .callback(move |q: Query| keep.lock().unwrap().push(q))
        .background()
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let _token = session
        .liveliness()
        .declare_token(keys::alive("stalled"))
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let opts = ClientOptions {
        timeout: Duration::from_millis(200),
        retries: 0,
        ..ClientOptions::default()
    };
    let client = client_for(&[&endpoint], opts, 1).await?;
    let cfg = config(
        Drive::Open { rate: 20.0 },
        u64::MAX,
        Duration::from_millis(500),
        Duration::ZERO,
    );
    let report = within("the load run", run_load(&client, cfg)).await??;
    assert_eq!(report.sent, 10);
    assert_eq!(report.ok, 0);
    assert_eq!(report.answered, 0);
    assert_eq!(
        report.errors.get("timeout"),
        Some(&10),
        "{:?}",
        report.errors
    );
    assert!(report.server.is_none(), "the fake answers no stats");
    held.lock().unwrap().clear();
    session.close().await.map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(())
}
