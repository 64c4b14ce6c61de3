//! Forecasts: both codecs, `cv` and a real SGAN model, scene edge cases, warnings,
//! interactions, seeds and batching, replica keys.

use std::time::Duration;

use neurosym_e2e::{crowd, crowd_with, sgan_server, start_server, test_config, walker, within};
use neurosym_proto::{Codec, Forecast, Horizon, Snapshot, keys, warning_codes};

type TestResult = anyhow::Result<()>;

fn ok(reply: Result<Forecast, neurosym_proto::ErrorReply>) -> anyhow::Result<Forecast> {
    reply.map_err(|e| anyhow::anyhow!("expected a forecast, got {e}"))
}

fn check_shape(f: &Forecast, agents: usize, samples: usize, horizon: usize) {
    assert_eq!(f.agents.len(), agents, "agents");
    assert_eq!(f.horizon as usize, horizon);
    for a in &f.agents {
        assert_eq!(a.samples.len(), samples, "samples of {}", a.id);
        for s in &a.samples {
            assert_eq!(s.len(), horizon);
            assert!(s.iter().flatten().all(|v| v.is_finite()));
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cv_answers_in_json_and_bincode() -> TestResult {
    let dir = tempfile::tempdir()?;
    let server = start_server(test_config(dir.path())).await?;
    for codec in [Codec::Json, Codec::Bincode] {
        for model in ["cv", keys::DEFAULT_MODEL] {
            let f = ok(server.predict(model, &crowd("r-cv", 3), codec).await?)?;
            assert_eq!(
                (f.request_id.as_str(), f.frame_id.as_str(), f.stamp),
                ("r-cv", "map", 10.0)
            );
            assert_eq!(
                (f.model.name.as_str(), f.model.version.as_str()),
                ("cv", "1")
            );
            assert_eq!(f.time_step, 0.4);
            check_shape(&f, 3, 20, 12);
            assert!(f.timings.total_us >= f.timings.inference_us && f.timings.batch_size >= 1);
        }
        // One sample is the deterministic constant velocity: 1.2 m/s * 0.4 s per step.
        let f = ok(server
            .predict("cv", &crowd_with("r1", 1, 1, None, None), codec)
            .await?)?;
        let last_x = 1.2 * 7.0 * 0.4;
        for (k, p) in f.agents[0].samples[0].iter().enumerate() {
            assert!(
                (p[0] - (last_x + 0.48 * (k + 1) as f64)).abs() < 1e-9,
                "step {k}: {p:?}"
            );
        }
    }
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sgan_model_answers_in_both_codecs() -> TestResult {
    let (server, _dir) = sgan_server(|_| {}).await?;
    for codec in [Codec::Json, Codec::Bincode] {
        let f = ok(server
            .predict("zara1", &crowd_with("r-sgan", 4, 5, Some(3), None), codec)
            .await?)?;
        assert_eq!(
            (f.model.name.as_str(), f.model.version.as_str()),
            ("zara1", "SGAN-20VP-20")
        );
        check_shape(&f, 4, 5, 12);
        // Plausible: nobody jumps more than 10 m in 4.8 s.
        for a in &f.agents {
            let last = crowd("x", 4)
                .agents
                .iter()
                .find(|t| t.id == a.id)
                .map(|t| *t.history.last().unwrap())
                .unwrap();
            for p in a.samples.iter().flatten() {
                assert!(
                    (p[0] - last.x).hypot(p[1] - last.y) < 10.0,
                    "{}: {p:?}",
                    a.id
                );
            }
        }
    }
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn empty_and_single_agent_scenes_are_served() -> TestResult {
    let (server, _dir) = sgan_server(|_| {}).await?;
    for model in ["cv", "zara1"] {
        let empty = ok(server
            .predict(
                model,
                &Snapshot::new("r0", 1.0, "map", vec![]),
                Codec::Bincode,
            )
            .await?)?;
        assert!(
            empty.agents.is_empty() && empty.warnings.is_empty(),
            "{model}: {empty:?}"
        );
        let one = ok(server
            .predict(model, &crowd_with("r1", 1, 3, Some(1), None), Codec::Json)
            .await?)?;
        check_shape(&one, 1, 3, 12);
    }
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn short_histories_are_extended_and_flagged() -> TestResult {
    let (server, _dir) = sgan_server(|_| {}).await?;
    let mut s = crowd("r-short", 2);
    s.agents
        .push(walker("late", [3.0, 3.0], [0.5, 0.0], 3, 0.4, 10.0));
    s.agents
        .push(walker("still", [5.0, 5.0], [0.0, 0.0], 1, 0.4, 10.0));
    s.options.samples = Some(2);
    let f = ok(server.predict("zara1", &s, Codec::Json).await?)?;
    check_shape(&f, 4, 2, 12);
    let flagged: Vec<_> = f
        .warnings
        .iter()
        .filter(|w| w.code == warning_codes::SHORT_HISTORY)
        .collect();
    assert_eq!(flagged.len(), 2, "{:?}", f.warnings);
    assert_eq!(flagged[0].agent.as_deref(), Some("late"));
    assert!(
        flagged[0].message.contains("5 earlier steps"),
        "{}",
        flagged[0].message
    );
    assert_eq!(flagged[1].agent.as_deref(), Some("still"));
    assert!(
        flagged[1].message.contains("single history point"),
        "{}",
        flagged[1].message
    );
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn interactions_agent_selection_and_horizon_options() -> TestResult {
    let (server, _dir) = sgan_server(|_| {}).await?;
    let mut s = crowd_with("r-int", 3, 2, Some(5), Some(Horizon::Seconds(1.0)));
    s.options.include_interactions = true;
    s.options.agents = Some(vec!["p1".into(), "ghost".into(), "p1".into()]);
    for model in ["zara1", "cv"] {
        let f = ok(server.predict(model, &s, Codec::Bincode).await?)?;
        // 1.0 s at 0.4 s per step rounds to 3 steps.
        check_shape(&f, 1, 2, 3);
        assert_eq!(f.agents[0].id, "p1");
        let codes: Vec<&str> = f.warnings.iter().map(|w| w.code.as_str()).collect();
        assert!(codes.contains(&warning_codes::HORIZON_ROUNDED), "{codes:?}");
        assert!(
            f.warnings
                .iter()
                .any(|w| w.code == warning_codes::UNKNOWN_AGENT
                    && w.agent.as_deref() == Some("ghost")),
            "{:?}",
            f.warnings
        );
        let int = f.interactions.expect("interactions were asked for");
        assert_eq!(
            (int.calculus.as_str(), int.steps, int.pairs.len()),
            ("QTC_C", 7, 6)
        );
        assert_eq!(int.agent_ids, ["p0", "p1", "p2"]);
        for pair in &int.pairs {
            assert_ne!(pair.ego, pair.other);
            assert_eq!((pair.states.len(), pair.alpha.len()), (7, 8));
            assert!(
                pair.states.iter().all(|st| st.len() == 4),
                "{:?}",
                pair.states
            );
        }
    }
    let exact = crowd_with("r-exact", 2, 1, Some(1), Some(Horizon::Seconds(4.8)));
    let f = ok(server.predict("zara1", &exact, Codec::Json).await?)?;
    assert_eq!(f.horizon, 12);
    assert!(
        f.warnings.is_empty() && f.interactions.is_none(),
        "{:?}",
        f.warnings
    );
    server.stop().await
}

/// Largest coordinate difference between two forecasts of the same shape.
fn max_difference(a: &Forecast, b: &Forecast) -> f64 {
    assert_eq!(a.agents.len(), b.agents.len());
    let mut worst = 0.0f64;
    for (x, y) in a.agents.iter().zip(&b.agents) {
        assert_eq!(
            (x.id.as_str(), x.samples.len()),
            (y.id.as_str(), y.samples.len())
        );
        for (p, q) in x.samples.iter().flatten().zip(y.samples.iter().flatten()) {
            worst = worst.max((p[0] - q[0]).abs()).max((p[1] - q[1]).abs());
        }
    }
    worst
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn same_seed_gives_the_same_forecast_even_when_batched() -> TestResult {
    // One worker that waits 30 ms for company: concurrent queries share forward passes.
    let (server, _dir) = sgan_server(|c| {
        c.workers = std::num::NonZeroUsize::MIN;
        c.max_batch_wait_us = 30_000;
    })
    .await?;
    let probe = crowd_with("probe", 3, 6, Some(42), None);
    let alone = ok(server.predict("zara1", &probe, Codec::Bincode).await?)?;
    let mut tasks = tokio::task::JoinSet::new();
    for i in 0..8u64 {
        let client = server.client.clone();
        let snapshot = if i == 3 {
            probe.clone()
        } else {
            crowd_with(&format!("other-{i}"), 2 + i as usize % 3, 4, Some(i), None)
        };
        tasks.spawn(async move {
            let bytes = Codec::Bincode.encode(&snapshot)?;
            let replies = client
                .get(keys::predict("zara1"))
                .payload(bytes)
                .encoding(Codec::Bincode.encoding())
                .consolidation(zenoh::query::ConsolidationMode::None)
                .timeout(Duration::from_secs(15))
                .await
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            let reply = replies
                .recv_async()
                .await
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            let sample = reply
                .result()
                .map_err(|e| anyhow::anyhow!("error reply: {e:?}"))?;
            let f: Forecast =
                Codec::Bincode.decode(&sample.payload().to_bytes(), &Default::default())?;
            anyhow::Ok(f)
        });
    }
    let mut batched = None;
    let mut biggest_batch = 0;
    while let Some(done) = within("batched forecasts", tasks.join_next()).await? {
        let f = done??;
        biggest_batch = biggest_batch.max(f.timings.batch_size);
        if f.request_id == "probe" {
            batched = Some(f);
        }
    }
    let batched = batched.expect("the probe was answered");
    assert!(
        batched.timings.batch_size > 1,
        "the probe ran alone: {:?}",
        batched.timings
    );
    assert!(biggest_batch > 1);
    // Batched, the same samples come out up to f32 rounding: a forward over more rows sums
    // in another order (GEMM blocking), a few 1e-7 m here; bit-identical when batched alike.
    let drift = max_difference(&batched, &alone);
    assert!(
        drift < 1e-4,
        "same seed, same forecast, batched or not (drift {drift} m)"
    );
    let again = ok(server.predict("zara1", &probe, Codec::Bincode).await?)?;
    assert_eq!(
        again.agents, alone.agents,
        "same seed alone again: bit-identical"
    );
    let json = ok(server.predict("zara1", &probe, Codec::Json).await?)?;
    assert_eq!(
        json.agents, alone.agents,
        "and in JSON (floats round-trip exactly)"
    );
    let reseeded = crowd_with("probe", 3, 6, Some(43), None);
    let other = ok(server.predict("zara1", &reseeded, Codec::Bincode).await?)?;
    assert_ne!(other.agents, alone.agents, "another seed, other samples");
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn replica_key_and_liveliness_token_reach_this_server() -> TestResult {
    let dir = tempfile::tempdir()?;
    let server = start_server(test_config(dir.path())).await?;
    let f = ok(server
        .predict_on(
            &keys::replica_predict(&server.zid, "cv"),
            &crowd("r-rep", 2),
            Codec::Json,
        )
        .await?)?;
    assert_eq!(f.model.name, "cv");
    let tokens = server
        .client
        .liveliness()
        .get(keys::ALIVE_ANY)
        .timeout(Duration::from_secs(5))
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let token = within("liveliness reply", tokens.recv_async())
        .await?
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let key = token
        .result()
        .map_err(|e| anyhow::anyhow!("{e:?}"))?
        .key_expr()
        .as_str()
        .to_owned();
    assert_eq!(keys::zid_from_alive_key(&key), Some(server.zid.as_str()));
    server.stop().await
}
