//! Backpressure: a burst over a tiny queue is answered `overloaded` for some queries and with
//! forecasts for the rest; every query gets exactly one reply.

use std::num::NonZeroUsize;

use neurosym_e2e::{crowd_with, sgan_server, within};
use neurosym_proto::{Codec, ErrorCode};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_burst_over_a_tiny_queue_is_partly_refused_and_fully_answered() -> anyhow::Result<()> {
    let (server, _dir) = sgan_server(|cfg| {
        cfg.workers = NonZeroUsize::new(1).expect("not zero");
        cfg.queue_capacity = NonZeroUsize::new(2).expect("not zero");
        cfg.max_batch = NonZeroUsize::new(1).expect("not zero");
    })
    .await?;
    let server = std::sync::Arc::new(server);

    const BURST: usize = 48;
    let mut tasks = tokio::task::JoinSet::new();
    for i in 0..BURST {
        let server = server.clone();
        // 24 agents x 20 samples: a few ms per forward, far slower than queries arrive.
        let snapshot = crowd_with(&format!("burst-{i}"), 24, 20, Some(i as u64), None);
        tasks.spawn(async move { server.predict("zara1", &snapshot, Codec::Bincode).await });
    }
    let (mut ok, mut overloaded) = (0, 0);
    while let Some(done) = within("the burst's replies", tasks.join_next()).await? {
        match done?? {
            Ok(f) => {
                assert_eq!(f.agents.len(), 24);
                ok += 1;
            }
            Err(e) if e.code == ErrorCode::Overloaded => {
                assert!(e.message.contains("queue is full"), "{e}");
                assert!(e.request_id.is_empty(), "refused before decoding");
                overloaded += 1;
            }
            Err(e) => anyhow::bail!("unexpected error reply: {e}"),
        }
    }
    assert_eq!(ok + overloaded, BURST);
    assert!(
        ok >= 1 && overloaded >= 1,
        "ok {ok}, overloaded {overloaded}"
    );
    let stats = server.stats().await?;
    assert_eq!(
        (stats.requests.ok, stats.requests.overloaded),
        (ok as u64, overloaded as u64)
    );
    assert_eq!(stats.queue_capacity, 2);
    std::sync::Arc::into_inner(server)
        .expect("all tasks are done")
        .stop()
        .await
}
