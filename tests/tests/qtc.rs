//! `neurosym/v1/qtc`: the labeller as a service gives what `neurosym qtc` gives on the same
//! tracks (a real ETH/UCY window, every calculus and both q1/q2 rules), filters pairs by id,
//! and answers bad requests and limits like predict, counted in stats.

use std::collections::BTreeMap;

use neurosym_client::cli::qtc::{QtcArgs, run as qtc_cli};
use neurosym_client::{ClientError, Target};
use neurosym_core::qtc::{Calculus, DEFAULT_ANGLE_THRESHOLD, DEFAULT_BC_DISTANCE, Q12Rule};
use neurosym_e2e::{library_client, start_cv_server, start_server, test_config, zara1_test_rows};
use neurosym_proto::{
    AgentTrack, Codec, ErrorCode, Q12, QtcCalculus, QtcParams, Snapshot, StampedPoint, keys,
};

type TestResult = anyhow::Result<()>;

const DT: f64 = 0.4;
const FRAMES: usize = 8;

/// The first window of 8 consecutive ZARA1 test frames (10 apart, 0.4 s) with at least 4
/// pedestrians in all of them, as a snapshot whose points lie exactly on the server's grid
/// (times `stamp - (7 - i)·0.4`, as the resampler computes them).
fn zara1_window() -> anyhow::Result<Snapshot> {
    let rows = zara1_test_rows()?;
    let mut by_frame: BTreeMap<i64, BTreeMap<i64, [f64; 2]>> = BTreeMap::new();
    for r in &rows {
        by_frame
            .entry(r.frame)
            .or_default()
            .insert(r.ped, [r.x, r.y]);
    }
    let frames: Vec<i64> = by_frame.keys().copied().collect();
    for start in frames.windows(FRAMES) {
        if start.windows(2).any(|w| w[1] - w[0] != 10) {
            continue;
        }
        let peds: Vec<i64> = by_frame[&start[0]]
            .keys()
            .copied()
            .filter(|p| start.iter().all(|f| by_frame[f].contains_key(p)))
            .collect();
        if peds.len() < 4 {
            continue;
        }
        let stamp = start[FRAMES - 1] as f64 / 25.0;
        let agents = peds
            .iter()
            .map(|p| AgentTrack {
                id: p.to_string(),
                kind: Default::default(),
                history: start
                    .iter()
                    .enumerate()
                    .map(|(i, f)| {
                        let [x, y] = by_frame[f][p];
                        StampedPoint {
                            t: stamp - (FRAMES - 1 - i) as f64 * DT,
                            x,
                            y,
                        }
                    })
                    .collect(),
            })
            .collect();
        return Ok(Snapshot::new("zara1-window", stamp, "world", agents));
    }
    anyhow::bail!("no window of {FRAMES} frames with 4 pedestrians in ZARA1 test")
}

/// `neurosym qtc` (the CLI's own function) on every ordered pair of `snapshot`'s tracks:
/// states by `(ego, other)`.
fn cli_states(
    snapshot: &Snapshot,
    calculus: Calculus,
    threshold: f64,
    q12: Q12Rule,
) -> anyhow::Result<BTreeMap<(String, String), Vec<String>>> {
    let track = |a: &AgentTrack| a.history.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>();
    let mut input = String::new();
    for k in &snapshot.agents {
        for l in snapshot.agents.iter().filter(|l| l.id != k.id) {
            let line = serde_json::json!({"id": [k.id, l.id], "k": track(k), "l": track(l)});
            input.push_str(&line.to_string());
            input.push('\n');
        }
    }
    let args = QtcArgs {
        calculus,
        threshold,
        bc_distance: DEFAULT_BC_DISTANCE,
        angle_threshold: DEFAULT_ANGLE_THRESHOLD,
        validate: false,
        collapse: false,
        q12,
    };
    let mut out = Vec::new();
    assert_eq!(qtc_cli(&args, input.as_bytes(), &mut out)?, 0);
    let mut states = BTreeMap::new();
    for line in String::from_utf8(out)?.lines() {
        let v: serde_json::Value = serde_json::from_str(line)?;
        let (ego, other): (String, String) = serde_json::from_value(v["id"].clone())?;
        let s: Vec<String> = serde_json::from_value(v["states"].clone())?;
        states.insert((ego, other), s);
    }
    Ok(states)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn labels_equal_neurosym_qtc_on_the_same_tracks() -> TestResult {
    let server = start_cv_server().await?;
    let client = library_client(&server).await?;
    let snapshot = zara1_window()?;
    let p = snapshot.agents.len();
    let cases = [
        (
            QtcCalculus::B,
            Calculus::B,
            0.0,
            Q12::Projection,
            Q12Rule::Projection,
        ),
        (
            QtcCalculus::C,
            Calculus::C,
            0.0,
            Q12::Projection,
            Q12Rule::Projection,
        ),
        (
            QtcCalculus::C,
            Calculus::C,
            0.02,
            Q12::Distance,
            Q12Rule::Distance,
        ),
        (
            QtcCalculus::Bc,
            Calculus::Bc,
            0.0,
            Q12::Projection,
            Q12Rule::Projection,
        ),
        (
            QtcCalculus::C2,
            Calculus::C2,
            0.01,
            Q12::Projection,
            Q12Rule::Projection,
        ),
    ];
    for (wire, core, threshold, q12, rule) in cases {
        let params = QtcParams {
            calculus: Some(wire),
            threshold: Some(threshold),
            q12: Some(q12),
            ..QtcParams::default()
        };
        let labels = client.label(&snapshot, &params).await?;
        assert!(labels.warnings.is_empty(), "{:?}", labels.warnings);
        assert_eq!((labels.frames as usize, labels.time_step), (FRAMES, DT));
        assert_eq!(labels.q12_rule, q12);
        let block = &labels.interactions;
        assert_eq!(block.pairs.len(), p * (p - 1));
        assert_eq!(block.threshold, threshold);
        let want = cli_states(&snapshot, core, threshold, rule)?;
        for pair in &block.pairs {
            let key = (pair.ego.clone(), pair.other.clone());
            assert_eq!(
                Some(&pair.states),
                want.get(&key),
                "{wire:?} threshold {threshold} {q12:?}: {key:?}"
            );
            assert_eq!(pair.alpha.len(), FRAMES);
            assert!(pair.alpha.iter().all(|a| (0.0..=1.0).contains(a)));
        }
    }
    // Default settings are the default model's (cv: QTC_C, threshold 0, projection).
    let labels = client.label(&snapshot, &QtcParams::default()).await?;
    assert_eq!(labels.interactions.calculus, "QTC_C");
    let want = cli_states(&snapshot, Calculus::C, 0.0, Q12Rule::Projection)?;
    assert!(
        labels.interactions.pairs.iter().all(|pair| {
            want.get(&(pair.ego.clone(), pair.other.clone())) == Some(&pair.states)
        })
    );
    // Only the pairs of one agent, in JSON as well as bincode.
    let robot = snapshot.agents[0].id.clone();
    let only = QtcParams {
        ids: Some(vec![robot.clone()]),
        ..QtcParams::default()
    };
    for codec in [Codec::Json, Codec::Bincode] {
        let selector = format!("{}?{}", keys::QTC, only.to_parameters());
        let reply = server
            .predict_raw(&selector, codec.encode(&snapshot)?, codec.encoding())
            .await?;
        let (bytes, encoding) = reply.map_err(|(b, _)| anyhow::anyhow!("{b:?}"))?;
        assert_eq!(encoding, codec.encoding());
        let labels: neurosym_proto::QtcLabels =
            codec.decode(&bytes, &neurosym_proto::DecodeLimits::default())?;
        assert_eq!(labels.interactions.pairs.len(), 2 * (p - 1));
        assert!(
            labels
                .interactions
                .pairs
                .iter()
                .all(|pair| pair.ego == robot || pair.other == robot)
        );
    }
    let stats = server.stats().await?;
    assert_eq!(stats.qtc.requests.ok, 8);
    assert_eq!(stats.qtc.latency_us.count, 8);
    assert_eq!(stats.requests.total(), 0, "predict counters untouched");
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_queries_and_limits_get_predicts_error_replies() -> TestResult {
    let dir = tempfile::tempdir()?;
    let mut cfg = test_config(dir.path());
    cfg.limits.max_agents = 3;
    let server = start_server(cfg).await?;
    let client = library_client(&server).await?;
    let snapshot = zara1_window()?;
    let code = |r: Result<neurosym_proto::QtcLabels, ClientError>| match r {
        Err(ClientError::Server { code, message, .. }) => (code, message),
        other => panic!("expected an error reply, got {other:?}"),
    };
    let (c, message) = code(client.label(&snapshot, &QtcParams::default()).await);
    assert_eq!(c, ErrorCode::BadRequest);
    assert!(message.contains("max_agents"), "{message}");
    let mut three = snapshot.clone();
    three.agents.truncate(3);
    let reply = server
        .predict_raw(
            &format!("{}?calculus=d", keys::QTC),
            Codec::Json.encode(&three)?,
            Codec::Json.encoding(),
        )
        .await?;
    let (bytes, _) = reply.expect_err("a bad calculus");
    let err: neurosym_proto::ErrorReply = serde_json::from_slice(&bytes)?;
    assert_eq!(
        (err.code, err.request_id.as_str()),
        (ErrorCode::BadRequest, "zara1-window")
    );
    assert!(err.message.contains("calculus"), "{}", err.message);
    let reply = server
        .predict_raw(keys::QTC, b"{not json".to_vec(), Codec::Json.encoding())
        .await?;
    assert!(reply.is_err());
    let frames = QtcParams {
        frames: Some(5000),
        ..QtcParams::default()
    };
    let (c, message) = code(client.label(&three, &frames).await);
    assert_eq!(c, ErrorCode::BadRequest);
    assert!(message.contains("max_history_points"), "{message}");
    assert!(client.label(&three, &QtcParams::default()).await.is_ok());
    // Predict still works beside it, and is counted apart.
    let forecast = client.predict_on(&Target::Shared, &three, "cv").await?;
    assert_eq!(forecast.agents.len(), 3);
    let stats = server.stats().await?;
    assert_eq!(
        (stats.qtc.requests.ok, stats.qtc.requests.bad_request),
        (1, 4)
    );
    assert_eq!(stats.requests.ok, 1);
    server.stop().await
}
