//! Deadlines (`options.deadline_ms`): a request still queued when its deadline passes is
//! answered `deadline_exceeded` without a forward pass, and counted.

use std::num::NonZeroUsize;

use neurosym_e2e::{crowd_with, sgan_server, start_cv_server, within};
use neurosym_proto::{Codec, ErrorCode};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_request_past_its_deadline_is_not_forwarded() -> anyhow::Result<()> {
    let server = start_cv_server().await?;
    let mut late = crowd_with("late-1", 3, 2, Some(1), None);
    late.options.deadline_ms = Some(0);
    let err = server
        .predict("cv", &late, Codec::Bincode)
        .await?
        .expect_err("a deadline of 0 ms has passed on arrival");
    assert_eq!(err.code, ErrorCode::DeadlineExceeded);
    assert_eq!(err.request_id, "late-1", "decoded, so the id is echoed");
    assert!(err.message.contains("deadline"), "{err}");
    let mut on_time = crowd_with("on-time", 3, 2, Some(1), None);
    on_time.options.deadline_ms = Some(60_000);
    assert!(server.predict("cv", &on_time, Codec::Json).await?.is_ok());
    let stats = server.stats().await?;
    assert_eq!(
        (stats.requests.deadline_exceeded, stats.requests.ok),
        (1, 1)
    );
    assert_eq!(stats.batches, 1, "only the request on time ran");
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn requests_that_expire_in_the_queue_are_answered_without_running() -> anyhow::Result<()> {
    let (server, _dir) = sgan_server(|cfg| {
        cfg.workers = NonZeroUsize::new(1).expect("not zero");
        cfg.max_batch = NonZeroUsize::new(1).expect("not zero");
    })
    .await?;
    let server = std::sync::Arc::new(server);
    const BURST: usize = 32;
    let mut tasks = tokio::task::JoinSet::new();
    for i in 0..BURST {
        let server = server.clone();
        // 24 agents x 20 samples: a few ms per forward, so most of the burst waits longer than
        // its 2 ms budget.
        let mut snapshot = crowd_with(&format!("d-{i}"), 24, 20, Some(i as u64), None);
        snapshot.options.deadline_ms = Some(2);
        tasks.spawn(async move { server.predict("zara1", &snapshot, Codec::Bincode).await });
    }
    let (mut ok, mut expired) = (0u64, 0u64);
    while let Some(done) = within("the burst's replies", tasks.join_next()).await? {
        match done?? {
            Ok(_) => ok += 1,
            Err(e) if e.code == ErrorCode::DeadlineExceeded => expired += 1,
            Err(e) => anyhow::bail!("unexpected error reply: {e}"),
        }
    }
    assert_eq!(ok + expired, BURST as u64);
    assert!(expired >= 1, "ok {ok}, expired {expired}");
    let stats = server.stats().await?;
    assert_eq!(stats.requests.deadline_exceeded, expired);
    assert_eq!(
        stats.batches, ok,
        "one forward per forecast, none for the expired"
    );
    std::sync::Arc::into_inner(server)
        .expect("all tasks are done")
        .stop()
        .await
}
