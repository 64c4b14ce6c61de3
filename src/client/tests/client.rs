//! The client library against real in-process servers (and fake replicas) over loopback:
//! predict in both codecs, typed error replies, control queries, round-robin spreading,
//! dropping a vanished replica, and the retry rules.

#![allow(clippy::unwrap_used)]

mod support;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use neurosym_client::{Client, ClientError, ClientOptions, Target};
use neurosym_proto::{Codec, ErrorCode, ErrorReply, Snapshot, keys};
use support::{client_for, eventually, peer_config, start_cv_server, start_cv_server_on, within};
use zenoh::Wait;
use zenoh::liveliness::LivelinessToken;
use zenoh::query::Query;

type TestResult = anyhow::Result<()>;

fn crossing() -> anyhow::Result<Snapshot> {
    let bytes = std::fs::read(support::repo_root().join("examples/scene-crossing.json"))?;
    Ok(Codec::Json.decode(&bytes, &Default::default())?)
}

async fn ok_count(client: &Client, zid: &str) -> anyhow::Result<u64> {
    Ok(within("stats", client.stats(zid)).await??.requests.ok)
}

/// The replica's `ok` count once it reaches `expected` (the server counts a reply just after
/// sending it, so a stats query right after the reply may be a hair early), or the last seen.
async fn ok_count_reaching(client: &Client, zid: &str, expected: u64) -> anyhow::Result<u64> {
    let deadline = Instant::now() + Duration::from_secs(2);
    loop {
        let n = ok_count(client, zid).await?;
        if n >= expected || Instant::now() > deadline {
            return Ok(n);
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn predict_answers_in_both_codecs() -> TestResult {
    let server = start_cv_server().await?;
    let scene = crossing()?;
    let bincode = client_for(&[&server.endpoint], ClientOptions::default(), 1).await?;
    let json = client_for(
        &[&server.endpoint],
        ClientOptions {
            codec: Codec::Json,
            ..ClientOptions::default()
        },
        1,
    )
    .await?;
    let a = within("predict (bincode)", bincode.predict(&scene, "cv")).await??;
    let b = within("predict (json)", json.predict(&scene, "default")).await??;
    assert_eq!(a.request_id, "crossing-1");
    assert_eq!(a.agents.len(), 4);
    for agent in &a.agents {
        assert_eq!(agent.samples.len(), 20);
        assert!(agent.samples.iter().all(|s| s.len() == 12));
    }
    // Same request, same seed, same model: the same samples, whatever the codec.
    assert_eq!(a.agents, b.agents);
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn server_errors_are_typed_and_not_retried() -> TestResult {
    let server = start_cv_server().await?;
    let client = client_for(&[&server.endpoint], ClientOptions::default(), 1).await?;
    let zid = client.replicas()[0].clone();
    let scene = crossing()?;
    match within("predict", client.predict(&scene, "no-such-model")).await? {
        // Refused before the payload is decoded, so without the request id.
        Err(ClientError::Server { code, .. }) => assert_eq!(code, ErrorCode::UnknownModel),
        other => panic!("expected unknown_model, got {other:?}"),
    }
    let mut big = scene.clone();
    big.options.samples = Some(100_000);
    match within("predict", client.predict(&big, "cv")).await? {
        Err(ClientError::Server {
            code,
            request_id,
            message,
        }) => {
            assert_eq!(code, ErrorCode::BadRequest);
            assert_eq!(request_id, "crossing-1");
            assert!(message.contains("samples"), "{message}");
        }
        other => panic!("expected bad_request, got {other:?}"),
    }
    assert!(matches!(
        client.predict(&scene, "a/b").await,
        Err(ClientError::InvalidModel { .. })
    ));
    tokio::time::sleep(Duration::from_millis(50)).await;
    let stats = within("stats", client.stats(&zid)).await??;
    assert_eq!(stats.requests.unknown_model, 1);
    assert_eq!(stats.requests.bad_request, 1, "a bad request is sent once");
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn control_queries_answer() -> TestResult {
    let server = start_cv_server().await?;
    let client = client_for(&[&server.endpoint], ClientOptions::default(), 1).await?;
    let zid = client.replicas()[0].clone();
    let models = within("models", client.models()).await??;
    assert!(models.models.iter().any(|m| m.name == "cv"), "{models:?}");
    let health = within("health", client.health()).await??;
    assert_eq!(health.len(), 1);
    assert_eq!(health[0].zid, zid);
    within("predict", client.predict(&crossing()?, "cv")).await??;
    assert_eq!(ok_count_reaching(&client, &zid, 1).await?, 1);
    let all = within("stats of all", client.stats_all()).await??;
    assert_eq!(all.len(), 1);
    assert_eq!(all[0].zid, zid);
    assert!(matches!(
        within("stats of nobody", client.stats("nobody")).await?,
        Err(ClientError::NoReply { .. })
    ));
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn predicts_spread_over_replicas_and_skip_a_stopped_one() -> TestResult {
    let a = start_cv_server().await?;
    let b = start_cv_server().await?;
    let client = client_for(&[&a.endpoint, &b.endpoint], ClientOptions::default(), 2).await?;
    let zids = client.replicas();
    let scene = crossing()?;
    for _ in 0..10 {
        within("predict", client.predict(&scene, "cv")).await??;
    }
    assert_eq!(ok_count_reaching(&client, &zids[0], 5).await?, 5);
    assert_eq!(ok_count_reaching(&client, &zids[1], 5).await?, 5);
    // Both replicas answer a forecast on their own key.
    for zid in &zids {
        let target = Target::Replica(zid.clone());
        within("predict_on", client.predict_on(&target, &scene, "cv")).await??;
    }
    // Stopping one withdraws its token: the client drops it and sends everything to the other.
    let a_zid = {
        let before = client.replicas();
        a.stop().await?;
        eventually("the stopped replica to be dropped", || async {
            Ok((client.replicas().len() == 1).then_some(()))
        })
        .await?;
        before
            .into_iter()
            .find(|z| !client.replicas().contains(z))
            .unwrap()
    };
    let b_zid = client.replicas()[0].clone();
    let before = ok_count_reaching(&client, &b_zid, 6).await?;
    for _ in 0..4 {
        within("predict", client.predict(&scene, "cv")).await??;
    }
    assert_eq!(
        ok_count_reaching(&client, &b_zid, before + 4).await?,
        before + 4
    );
    assert_ne!(a_zid, b_zid);
    b.stop().await
}

/// How a fake replica answers predict queries on its replica key.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fake {
    /// Declares its token but no queryable (a replica that has just gone).
    Vanished,
    /// Keeps every query unanswered (a stalled replica).
    Stalled,
    /// Answers with this error code.
    Refuses(ErrorCode),
    /// Keeps its first query unanswered (one lost with a link), answers the others with
    /// this error code.
    DropsFirstThenRefuses(ErrorCode),
}

/// A fake replica: its own session listening on a free port, a liveliness token, and,
/// unless vanished, a queryable on its replica predict keys.
struct FakeReplica {
    session: zenoh::Session,
    _token: LivelinessToken,
    endpoint: String,
    /// Queries it got.
    hits: Arc<AtomicUsize>,
    /// Queries it keeps unanswered (stalled mode).
    held: Arc<Mutex<Vec<Query>>>,
}

impl FakeReplica {
    /// Drops the queries it holds (answering nothing) and closes its session.
    async fn close(self) -> anyhow::Result<()> {
        self.held.lock().unwrap().clear();
        self.session
            .close()
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))
    }
}

async fn fake_replica(zid: &str, mode: Fake) -> anyhow::Result<FakeReplica> {
    let endpoint = support::free_endpoint()?;
    let session = support::listening_session(&endpoint).await?;
    let hits = Arc::new(AtomicUsize::new(0));
    let held: Arc<Mutex<Vec<Query>>> = Arc::default();
    if mode != Fake::Vanished {
        let (hits, held) = (hits.clone(), held.clone());
        session
            .declare_queryable(keys::replica_predict_any(zid))
            .complete(true)
            .callback(move |query: Query| {
                let hit = hits.fetch_add(1, Ordering::SeqCst);
                let refuse = match mode {
                    Fake::Refuses(code) => Some(code),
                    Fake::DropsFirstThenRefuses(code) if hit > 0 => Some(code),
                    _ => None,
                };
                match refuse {
                    Some(code) => {
                        let body = serde_json::to_vec(&ErrorReply::new("", code, "fake")).unwrap();
                        query
                            .reply_err(body)
                            .encoding("application/json")
                            .wait()
                            .unwrap();
                    }
                    None => held.lock().unwrap().push(query),
                }
            })
            .background()
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    let token = session
        .liveliness()
        .declare_token(keys::alive(zid))
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(FakeReplica {
        session,
        _token: token,
        endpoint,
        hits,
        held,
    })
}

/// Sends two predicts through a client that knows the real server and the fake (round robin
/// sends at least one of the two to the fake first); returns their results and the fake's hits.
async fn two_predicts(
    mode: Fake,
    opts: ClientOptions,
) -> anyhow::Result<(Vec<Result<(), ClientError>>, usize, Duration)> {
    let server = start_cv_server().await?;
    let fake = fake_replica("fakereplica", mode).await?;
    let client = client_for(&[&server.endpoint, &fake.endpoint], opts, 2).await?;
    let scene = crossing()?;
    let start = Instant::now();
    let mut results = Vec::new();
    for _ in 0..2 {
        results.push(
            within("predict", client.predict(&scene, "cv"))
                .await?
                .map(|_| ()),
        );
    }
    let elapsed = start.elapsed();
    let hits = fake.hits.load(Ordering::SeqCst);
    fake.close().await?;
    server.stop().await?;
    Ok((results, hits, elapsed))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn vanished_replica_is_retried_on_another() -> TestResult {
    let (results, _, _) = two_predicts(Fake::Vanished, ClientOptions::default()).await?;
    assert!(results.iter().all(Result::is_ok), "{results:?}");
    // Without the retry, the query that went to the vanished replica is lost.
    let no_retry = ClientOptions {
        retries: 0,
        ..ClientOptions::default()
    };
    let (results, _, _) = two_predicts(Fake::Vanished, no_retry).await?;
    assert!(
        results
            .iter()
            .any(|r| matches!(r, Err(ClientError::NoReply { .. }))),
        "{results:?}"
    );
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stalled_replica_times_out_and_is_retried_once() -> TestResult {
    let opts = ClientOptions {
        timeout: Duration::from_millis(300),
        ..ClientOptions::default()
    };
    let (results, hits, elapsed) = two_predicts(Fake::Stalled, opts).await?;
    assert!(results.iter().all(Result::is_ok), "{results:?}");
    assert!(
        (1..=2).contains(&hits),
        "{hits} queries reached the stalled replica"
    );
    assert!(elapsed < Duration::from_secs(3), "{elapsed:?}");
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn overload_is_retried_but_bad_request_is_not() -> TestResult {
    let (results, hits, _) = two_predicts(
        Fake::Refuses(ErrorCode::Overloaded),
        ClientOptions::default(),
    )
    .await?;
    assert!(results.iter().all(Result::is_ok), "{results:?}");
    assert!(hits >= 1);
    let (results, hits, _) = two_predicts(
        Fake::Refuses(ErrorCode::BadRequest),
        ClientOptions::default(),
    )
    .await?;
    let refused = results
        .iter()
        .filter(|r| matches!(r, Err(e) if e.code() == Some(ErrorCode::BadRequest)))
        .count();
    // Every query the fake refused came back refused: none was rescued by a retry.
    assert!(refused >= 1, "{results:?}");
    assert_eq!(refused, hits, "{results:?}");
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn no_server_means_no_reply_at_once() -> TestResult {
    let nowhere = support::free_endpoint()?;
    let client = within(
        "the client session to open",
        Client::connect(peer_config(&[], &[&nowhere])?, ClientOptions::default()),
    )
    .await??;
    let start = Instant::now();
    let err = within("predict", client.predict(&crossing()?, "cv"))
        .await?
        .unwrap_err();
    assert!(matches!(err, ClientError::NoReply { .. }), "{err}");
    assert!(
        start.elapsed() < Duration::from_secs(1),
        "no queryable: no wait"
    );
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_predict_waits_for_vanished_replicas_to_come_back() -> TestResult {
    // The only replica goes (as every token does when the router restarts), and a predict is
    // sent while none is known: it must wait for the replica to come back, not fail at once.
    let endpoint = support::free_endpoint()?;
    let first = start_cv_server_on(&endpoint).await?;
    // Reconnect to the endpoint quickly once the new server listens there.
    let config = support::reconnecting_config(&endpoint)?;
    let opts = ClientOptions {
        timeout: Duration::from_secs(5),
        ..ClientOptions::default()
    };
    let client = within("the client session to open", Client::connect(config, opts)).await??;
    assert_eq!(client.wait_for_replicas(1, support::WAIT).await, 1);
    first.stop().await?;
    eventually("the replica to be dropped", || async {
        Ok(client.replicas().is_empty().then_some(()))
    })
    .await?;

    let scene = crossing()?;
    let predict = {
        let client = client.clone();
        tokio::spawn(async move { client.predict(&scene, "cv").await })
    };
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert!(
        !predict.is_finished(),
        "the predict did not wait for a replica"
    );
    let second = start_cv_server_on(&endpoint).await?;
    let forecast = within("the predict", predict).await???;
    assert_eq!(forecast.model.name, "cv");
    assert_eq!(client.replicas().len(), 1);
    second.stop().await?;
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_timeout_with_no_other_replica_is_retried_on_the_same_one() -> TestResult {
    // A router restart can drop a query in flight, and bring its replica back before the
    // others: the timed-out query then goes to the same replica again instead of failing.
    // The fake answers the second query with `bad_request`, which proves it got the retry.
    let fake = fake_replica(
        "lonereplica",
        Fake::DropsFirstThenRefuses(ErrorCode::BadRequest),
    )
    .await?;
    let opts = ClientOptions {
        timeout: Duration::from_millis(300),
        ..ClientOptions::default()
    };
    let client = client_for(&[&fake.endpoint], opts, 1).await?;
    let err = within("predict", client.predict(&crossing()?, "cv"))
        .await?
        .unwrap_err();
    assert_eq!(err.code(), Some(ErrorCode::BadRequest), "{err}");
    assert_eq!(fake.hits.load(Ordering::SeqCst), 2);
    fake.close().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_query_that_reached_no_replica_costs_no_retry() -> TestResult {
    // The stalled replica takes the only retry (a timeout); the vanished one is then found
    // without a queryable (no reply at all), which must not end the predict: the query was
    // in flight nowhere, so it goes on to the real server.
    let server = start_cv_server().await?;
    let stalled = fake_replica("stalledreplica", Fake::Stalled).await?;
    let vanished = fake_replica("vanishedreplica", Fake::Vanished).await?;
    let opts = ClientOptions {
        timeout: Duration::from_millis(300),
        ..ClientOptions::default()
    };
    let client = client_for(
        &[&server.endpoint, &stalled.endpoint, &vanished.endpoint],
        opts,
        3,
    )
    .await?;
    let scene = crossing()?;
    // Round robin starts every replica in turn, so some predict meets stalled → vanished
    // → server, or vanished → stalled → server; each must end with a forecast.
    for _ in 0..6 {
        within("predict", client.predict(&scene, "cv")).await??;
    }
    assert!(stalled.hits.load(Ordering::SeqCst) >= 1);
    stalled.close().await?;
    vanished.close().await?;
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_predict_ends_within_its_bound() -> TestResult {
    // A lone replica that never answers: the first attempt times out, the retry goes to the
    // same replica (no other is known) and times out too; the predict returns `Timeout`
    // within `predict_bound` (plus zenoh's timeout-reply grace), after exactly two attempts.
    let fake = fake_replica("silentreplica", Fake::Stalled).await?;
    let opts = ClientOptions {
        timeout: Duration::from_millis(300),
        ..ClientOptions::default()
    };
    let bound = opts.predict_bound();
    assert_eq!(bound, Duration::from_millis(900));
    let client = client_for(&[&fake.endpoint], opts, 1).await?;
    let start = Instant::now();
    let err = within("predict", client.predict(&crossing()?, "cv"))
        .await?
        .unwrap_err();
    let elapsed = start.elapsed();
    assert!(matches!(err, ClientError::Timeout { .. }), "{err}");
    assert_eq!(fake.hits.load(Ordering::SeqCst), 2);
    assert!(
        elapsed <= bound + Duration::from_millis(400),
        "{elapsed:?} > {bound:?}"
    );
    fake.close().await
}
