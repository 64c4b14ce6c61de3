//! Graceful shutdown: every query accepted before the signal is answered with a forecast, and
//! `run` returns cleanly.

use std::num::NonZeroUsize;

use neurosym_e2e::{crowd_with, eventually, sgan_server, within};
use neurosym_proto::Codec;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_answers_every_accepted_query() -> anyhow::Result<()> {
    let (mut server, _dir) = sgan_server(|cfg| {
        cfg.workers = NonZeroUsize::new(1).expect("not zero");
        cfg.max_batch = NonZeroUsize::new(1).expect("not zero");
    })
    .await?;

    // Heavy enough that the queue cannot drain before every query is in: 24 scenes of 128 agents
    // (tens of ms each on the fast inference path, one worker).
    const N: usize = 24;
    let mut tasks = tokio::task::JoinSet::new();
    for i in 0..N {
        let client = server.client.clone();
        let snapshot = crowd_with(&format!("drain-{i}"), 128, 20, Some(i as u64), None);
        tasks.spawn(async move {
            let bytes = Codec::Bincode.encode(&snapshot)?;
            let replies = client
                .get(neurosym_proto::keys::predict("zara1"))
                .payload(bytes)
                .encoding(Codec::Bincode.encoding())
                .consolidation(zenoh::query::ConsolidationMode::None)
                .timeout(std::time::Duration::from_secs(15))
                .await
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            let mut answers = Vec::new();
            while let Ok(reply) = replies.recv_async().await {
                answers.push(reply.result().is_ok());
            }
            anyhow::Ok(answers)
        });
    }
    // Wait until every query is in the server (answered, queued, or the one in the worker).
    let depth = eventually("all queries accepted", || async {
        let stats = server.stats().await?;
        let seen = stats.requests.total() + u64::from(stats.queue_depth);
        Ok((seen + 1 >= N as u64).then_some(stats.queue_depth))
    })
    .await?;
    assert!(
        depth >= 1,
        "the queue had drained before the signal; nothing left to test"
    );
    server.trigger_shutdown();
    let mut ok = 0;
    while let Some(done) = within("the drained replies", tasks.join_next()).await? {
        let answers = done??;
        assert_eq!(answers.len(), 1, "exactly one reply per query");
        ok += usize::from(answers[0]);
    }
    assert_eq!(
        ok, N,
        "every accepted query got a forecast (queue depth at the signal: {depth})"
    );
    server.stop().await
}
