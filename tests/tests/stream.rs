//! The streaming mode: a real ETH/UCY test sequence replayed at its frame rate gives the
//! forecasts that predict queries of the same windows give; bad frames and limits are
//! answered on the error key; a flood is bounded and counted; a stream outlives a server
//! restart, with a clean history.

use std::time::Duration;

use neurosym_client::cli::stream::replay_frames;
use neurosym_client::{Client, ClientOptions, StreamEvent, StreamHandle};
use neurosym_e2e::{
    eventually, library_client, peer_config, reconnecting_config, replay_tracks, sgan_server,
    start_cv_server_on, start_server, test_config, within, zara1_test_rows,
};
use neurosym_proto::{
    Codec, ErrorCode, ErrorReply, Forecast, Observation, ObservedAgent, PredictOptions, Snapshot,
    warning_codes,
};

type TestResult = anyhow::Result<()>;

/// Waits up to 20 s for the next event of `stream`.
async fn next(stream: &StreamHandle) -> anyhow::Result<StreamEvent> {
    stream
        .next(Duration::from_secs(20))
        .await?
        .ok_or_else(|| anyhow::anyhow!("no event on stream {}", stream.name()))
}

async fn next_error(stream: &StreamHandle) -> anyhow::Result<ErrorReply> {
    match next(stream).await? {
        StreamEvent::Error(e) => Ok(e),
        StreamEvent::Forecast(f) => {
            anyhow::bail!("expected an error, got forecast {}", f.request_id)
        }
    }
}

async fn next_forecast(stream: &StreamHandle) -> anyhow::Result<Forecast> {
    match next(stream).await? {
        StreamEvent::Forecast(f) => Ok(*f),
        StreamEvent::Error(e) => anyhow::bail!("expected a forecast, got {e}"),
    }
}

/// The predict snapshot of frame `i`'s window: every agent of the frame with all its points of
/// frames `0..=i` (the test keeps every point: history and timeout are longer than the replay).
fn window(frames: &[Observation], i: usize, stream: &str) -> Snapshot {
    let now = &frames[i];
    let agents = replay_tracks(frames, i, |t| t);
    let mut s = Snapshot::new(
        format!("{stream}/{}", now.seq),
        now.stamp,
        &now.frame_id,
        agents,
    );
    s.options = now.options.clone();
    s
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replayed_test_sequence_gets_the_forecasts_of_its_windows() -> TestResult {
    let (server, _dir) = sgan_server(|c| {
        c.stream.history_s = 100.0;
        c.stream.agent_timeout_s = 100.0;
    })
    .await?;
    let client = library_client(&server).await?;
    let options = PredictOptions {
        samples: Some(3),
        seed: Some(7),
        ..PredictOptions::default()
    };
    let frames = replay_frames(&zara1_test_rows()?, 25.0, None, Some(16), "zara1", &options);
    let stream = client.open_stream("zara1-replay").await?;
    // At the file's frame rate: one frame every 0.4 s.
    let started = tokio::time::Instant::now();
    let mut got = Vec::new();
    for frame in &frames {
        let at = Duration::from_secs_f64(frame.stamp - frames[0].stamp);
        tokio::time::sleep_until(started + at).await;
        stream.publish(frame).await?;
        while let Some(event) = stream.try_next()? {
            got.push(event);
        }
    }
    while got.len() < frames.len() {
        got.push(next(&stream).await?);
    }
    for (i, event) in got.iter().enumerate() {
        let StreamEvent::Forecast(streamed) = event else {
            anyhow::bail!("frame {i}: {event:?}");
        };
        assert_eq!(streamed.request_id, format!("zara1-replay/{i}"), "in order");
        let query = window(&frames, i, "zara1-replay");
        let asked = server
            .predict("zara1", &query, Codec::Bincode)
            .await?
            .map_err(|e| anyhow::anyhow!("frame {i}: {e}"))?;
        assert_eq!(streamed.model, asked.model);
        assert_eq!(streamed.stamp, asked.stamp);
        assert_eq!(
            streamed.agents, asked.agents,
            "frame {i}: the same forecast"
        );
        assert_eq!(streamed.warnings, asked.warnings, "frame {i}");
    }
    // Early frames have short histories; by frame 8 the window is full for those seen since 0.
    let StreamEvent::Forecast(first) = &got[0] else {
        unreachable!()
    };
    assert!(
        first
            .warnings
            .iter()
            .any(|w| w.code == warning_codes::SHORT_HISTORY)
    );
    let stats = server.stats().await?;
    let s = &stats.streams;
    assert_eq!((s.frames.received, s.frames.accepted), (16, 16));
    assert_eq!((s.forecasts.ok, s.forecasts_dropped), (16, 0));
    assert_eq!((s.streams, s.latency_us.count), (1, 16));
    assert!(s.agents >= 1 && s.memory_bytes > 0);
    server.stop().await
}

fn frame(seq: u64, stamp: f64, agents: &[(&str, f64)]) -> Observation {
    let agents = agents
        .iter()
        .map(|&(id, x)| ObservedAgent::pedestrian(id, x, 0.0));
    Observation {
        model: Some("cv".into()),
        options: PredictOptions {
            samples: Some(1),
            ..PredictOptions::default()
        },
        ..Observation::new(seq, stamp, "map", agents.collect())
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_frames_and_limits_are_answered_on_the_error_key() -> TestResult {
    let dir = tempfile::tempdir()?;
    let mut cfg = test_config(dir.path());
    cfg.stream.max_streams = 1;
    cfg.stream.max_agents = 3;
    let server = start_server(cfg).await?;
    let client = library_client(&server).await?;
    let a = client.open_stream("a").await?;
    a.publish(&frame(0, 1.0, &[("p", 0.0)])).await?;
    assert_eq!(next_forecast(&a).await?.request_id, "a/0");
    // Not an observation at all: published raw.
    server
        .client
        .put(neurosym_proto::keys::observe("a"), "{not json")
        .encoding("application/json")
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let e = next_error(&a).await?;
    assert_eq!((e.code, e.request_id.as_str()), (ErrorCode::BadRequest, ""));
    let cases = [
        (frame(1, 1.0, &[("p", 1.0)]), "not after"),
        (frame(1, 1.4, &[("p", 1.0), ("p", 2.0)]), "more than once"),
        (
            frame(1, 1.4, &[("p", 1.0), ("q", 1.0), ("r", 1.0), ("s", 1.0)]),
            "stream.max_agents",
        ),
    ];
    for (bad, says) in cases {
        a.publish(&bad).await?;
        let e = next_error(&a).await?;
        assert_eq!(
            (e.code, e.request_id.as_str()),
            (ErrorCode::BadRequest, "a/1")
        );
        assert!(e.message.contains(says), "{}", e.message);
    }
    let mut unknown = frame(1, 1.4, &[("p", 0.4)]);
    unknown.model = Some("nosuch".into());
    a.publish(&unknown).await?;
    let e = next_error(&a).await?;
    assert_eq!(e.code, ErrorCode::UnknownModel, "{e}");
    let b = client.open_stream("b").await?;
    b.publish(&frame(0, 1.0, &[("p", 0.0)])).await?;
    let e = next_error(&b).await?;
    assert_eq!(e.code, ErrorCode::Overloaded);
    assert!(e.message.contains("stream.max_streams"), "{}", e.message);
    // The stream is unharmed: its next good frame is forecast, one point later.
    a.publish(&frame(2, 1.8, &[("p", 0.8)])).await?;
    let f = next_forecast(&a).await?;
    assert_eq!((f.request_id.as_str(), f.agents.len()), ("a/2", 1));
    let stats = server.stats().await?;
    let s = &stats.streams;
    assert_eq!(
        (s.frames.received, s.frames.accepted, s.frames.rejected),
        (8, 3, 5)
    );
    assert_eq!((s.forecasts.ok, s.forecasts.unknown_model), (2, 1));
    assert_eq!(s.streams, 1);
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flood_is_bounded_and_every_frame_is_accounted_for() -> TestResult {
    let (server, _dir) = sgan_server(|c| {
        c.stream.inbox_capacity = std::num::NonZeroUsize::new(8).expect("8");
    })
    .await?;
    let client = library_client(&server).await?;
    let stream = client.open_stream("flood").await?;
    let sent = 300u64;
    for seq in 0..sent {
        let agents: Vec<(String, f64)> = (0..20)
            .map(|a| (format!("p{a}"), a as f64 + 0.01 * seq as f64))
            .collect();
        let agents: Vec<(&str, f64)> = agents.iter().map(|(id, x)| (id.as_str(), *x)).collect();
        let mut f = frame(seq, seq as f64 * 0.04, &agents);
        f.model = Some("zara1".into());
        f.options.samples = Some(20);
        stream.publish(&f).await?;
    }
    // Frames are puts with zenoh's default congestion control, which drops a sample when the
    // link's queue is full (a starved machine): every frame that arrives must be accounted for,
    // and the count that arrived must have settled (unchanged for half a second).
    let seen = std::cell::Cell::new((u64::MAX, std::time::Instant::now()));
    let s = eventually("every frame that arrived to be handled", || async {
        let s = server.stats().await?.streams;
        let f = &s.frames;
        let handled = f.accepted + f.rejected + f.dropped + f.elsewhere;
        let forecasts = s.forecasts.total() + s.forecasts_dropped;
        if seen.get().0 != f.received {
            seen.set((f.received, std::time::Instant::now()));
        }
        let settled = f.received == sent || seen.get().1.elapsed() > Duration::from_millis(500);
        Ok((settled && handled == f.received && forecasts == f.accepted).then_some(s))
    })
    .await?;
    assert!(
        s.frames.received * 10 >= sent * 8,
        "most frames arrive: {s:?}"
    );
    assert_eq!(s.forecasts.total(), s.forecasts.ok, "no errors");
    assert!(
        s.forecasts_dropped + s.frames.dropped > 0,
        "a flood faster than the forwards drops stale work: {s:?}"
    );
    assert!(s.forecasts.ok >= 1);
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stream_survives_a_server_restart_with_a_clean_history() -> TestResult {
    let endpoint = neurosym_e2e::free_endpoint()?;
    let first = start_cv_server_on(&endpoint).await?;
    let config = reconnecting_config(&endpoint)?;
    let opts = ClientOptions {
        discovery: false,
        ..ClientOptions::default()
    };
    let client = within("the client session", Client::connect(config, opts)).await??;
    let stream = eventually("the stream to be routed", || async {
        Ok(Some(client.open_stream("robot").await?))
    })
    .await?;
    let mut seq = 0u64;
    let mut send = |stream_stamp: f64| {
        seq += 1;
        frame(seq, stream_stamp, &[("p", stream_stamp)])
    };
    // A full window of frames: the last forecast has no short history.
    let mut last = None;
    for i in 0..8 {
        let f = send(i as f64 * 0.4);
        stream.publish(&f).await?;
        last = Some(next_forecast(&stream).await?);
    }
    let last = last.expect("eight forecasts");
    assert!(last.warnings.is_empty(), "{:?}", last.warnings);
    first.stop().await?;
    let second = start_cv_server_on(&endpoint).await?;
    // The same stream, the same key: frames go on until the new server answers.
    let mut stamp = 3.2;
    let after = within("a forecast from the restarted server", async {
        loop {
            stream.publish(&send(stamp)).await?;
            stamp += 0.4;
            if let Some(StreamEvent::Forecast(f)) = stream.next(Duration::from_millis(300)).await? {
                return anyhow::Ok(*f);
            }
        }
    })
    .await??;
    assert!(
        after
            .warnings
            .iter()
            .any(|w| w.code == warning_codes::SHORT_HISTORY),
        "the restarted server starts from a clean history: {:?}",
        after.warnings
    );
    let stats = second.stats().await?;
    assert_eq!(stats.streams.streams, 1);
    second.stop().await?;
    client.close().await?;
    Ok(())
}

/// One forecast path: a stream's forecast waits in the predict queue and is batched with a
/// predict query of the same model (one forward for both).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stream_forecast_and_a_predict_query_share_one_batch() -> TestResult {
    let dir = tempfile::tempdir()?;
    let mut cfg = test_config(dir.path());
    cfg.workers = std::num::NonZeroUsize::MIN;
    // The worker waits this long for more requests of the batch's model.
    cfg.max_batch_wait_us = 1_500_000;
    let server = start_server(cfg).await?;
    let client = library_client(&server).await?;
    let stream = client.open_stream("batched").await?;
    stream
        .publish(&frame(0, 10.0, &[("a", 0.0), ("b", 3.0)]))
        .await?;
    let query = neurosym_e2e::crowd_with("query", 2, 1, Some(1), None);
    let asked = server
        .predict("cv", &query, Codec::Json)
        .await?
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let streamed = next_forecast(&stream).await?;
    assert_eq!(
        (asked.timings.batch_size, streamed.timings.batch_size),
        (2, 2),
        "one forward for the query and the stream's forecast"
    );
    server.stop().await
}

/// Two replicas that see each other: each stream is served by one of them (its owner by
/// rendezvous hashing), so a stream's subscriber gets one forecast per frame, not two; the
/// other counts the frames as `elsewhere`. When the owner stops, the other takes its streams.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn each_stream_is_served_by_one_replica_and_moves_when_it_goes() -> TestResult {
    let models = tempfile::tempdir()?;
    let a = start_server(test_config(models.path())).await?;
    let b = neurosym_e2e::start_replica(
        test_config(models.path()),
        &neurosym_e2e::free_endpoint()?,
        &[&a.endpoint],
    )
    .await?;
    let config = peer_config(&[], &[&a.endpoint, &b.endpoint])?;
    let opts = ClientOptions {
        discovery: false,
        ..ClientOptions::default()
    };
    let client = within("the client session", Client::connect(config, opts)).await??;
    // Each replica sees the other's token before the frames start.
    tokio::time::sleep(Duration::from_millis(500)).await;
    let names: Vec<String> = (0..8).map(|i| format!("robot-{i}")).collect();
    let mut streams = Vec::new();
    for name in &names {
        streams.push(client.open_stream(name).await?);
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    let frames = 4u64;
    for seq in 0..frames {
        for s in &streams {
            s.publish(&frame(seq, seq as f64 * 0.4, &[("p", seq as f64 * 0.5)]))
                .await?;
        }
        for s in &streams {
            next_forecast(s).await?;
        }
    }
    // No second forecast of any frame arrives.
    tokio::time::sleep(Duration::from_millis(300)).await;
    for s in &streams {
        assert!(
            s.try_next()?.is_none(),
            "stream {} got a duplicate",
            s.name()
        );
    }
    let (sa, sb) = (a.stats().await?.streams, b.stats().await?.streams);
    let total = frames * names.len() as u64;
    assert_eq!((sa.frames.received, sb.frames.received), (total, total));
    assert_eq!(
        sa.frames.accepted + sb.frames.accepted,
        total,
        "{sa:?} {sb:?}"
    );
    assert_eq!(sa.frames.elsewhere + sb.frames.elsewhere, total);
    assert!(
        sa.frames.accepted > 0 && sb.frames.accepted > 0,
        "8 streams on one replica"
    );
    // A stops: B serves every stream (with a clean history for the ones it takes over).
    a.stop().await?;
    tokio::time::sleep(Duration::from_millis(500)).await;
    for s in &streams {
        s.publish(&frame(frames, frames as f64 * 0.4, &[("p", 2.0)]))
            .await?;
        next_forecast(s).await?;
    }
    let after = b.stats().await?.streams;
    assert_eq!(
        after.frames.accepted,
        sb.frames.accepted + names.len() as u64
    );
    b.stop().await
}
