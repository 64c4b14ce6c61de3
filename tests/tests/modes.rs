//! Per-person modes through the server: K paths with confidences per agent, reduced from M
//! seeded draws, in both codecs; the same seed gives the same modes; bad mode options are
//! `bad_request`; the built-in fans are served; the server's `[modes] rule` picks the reduction.

use neurosym_core::modes::ClusterRule;
use neurosym_e2e::{TestServer, crowd_with, start_server, test_config};
use neurosym_proto::{AgentForecast, Codec, ErrorCode, Forecast, Snapshot};

type TestResult = anyhow::Result<()>;

fn with_modes(id: &str, modes: Option<u32>, draws: Option<u32>) -> Snapshot {
    let mut s = crowd_with(id, 3, 5, Some(11), None);
    s.options.modes = modes;
    s.options.draws = draws;
    s
}

async fn forecast(
    server: &TestServer,
    model: &str,
    s: &Snapshot,
    codec: Codec,
) -> anyhow::Result<Forecast> {
    server
        .predict(model, s, codec)
        .await?
        .map_err(|e| anyhow::anyhow!("expected a forecast, got {e}"))
}

/// An agent's mode confidences sum to 1, highest first.
fn assert_confidences(a: &AgentForecast) {
    let sum: f64 = a.modes.iter().map(|m| m.confidence).sum();
    assert!(
        (sum - 1.0).abs() < 1e-9,
        "{}: confidences sum to {sum}",
        a.id
    );
    assert!(
        a.modes
            .windows(2)
            .all(|w| w[0].confidence >= w[1].confidence),
        "{}: highest confidence first",
        a.id
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn modes_come_with_confidences_that_sum_to_one() -> TestResult {
    let dir = tempfile::tempdir()?;
    let server = start_server(test_config(dir.path())).await?;
    let mut by_codec = Vec::new();
    for codec in [Codec::Json, Codec::Bincode] {
        let f = forecast(&server, "cv", &with_modes("m", Some(6), Some(60)), codec).await?;
        for a in &f.agents {
            assert_eq!(a.samples.len(), 5, "the joint samples asked for");
            assert!(
                (1..=6).contains(&a.modes.len()),
                "{}: {} modes",
                a.id,
                a.modes.len()
            );
            assert_confidences(a);
            assert!(a.modes.iter().all(|m| m.path.len() == f.horizon as usize));
        }
        by_codec.push(f.agents);
    }
    assert_eq!(
        by_codec[0], by_codec[1],
        "the same seed, the same modes in both codecs"
    );
    // Without `modes`, none.
    let plain = forecast(&server, "cv", &with_modes("p", None, Some(60)), Codec::Json).await?;
    assert!(plain.agents.iter().all(|a| a.modes.is_empty()));
    // The fixed fan: 20 offsets, reduced to 4 modes.
    let fan = forecast(
        &server,
        "fan",
        &with_modes("f", Some(4), Some(20)),
        Codec::Json,
    )
    .await?;
    assert_eq!(fan.model.name, "fan");
    assert!(fan.agents.iter().all(|a| a.modes.len() == 4));
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_mode_options_are_bad_requests() -> TestResult {
    let dir = tempfile::tempdir()?;
    let server = start_server(test_config(dir.path())).await?;
    let max = test_config(dir.path()).limits;
    for (modes, draws, says) in [
        (Some(0), None, "options.modes"),
        (Some(max.max_modes + 1), None, "max_modes"),
        (Some(6), Some(0), "options.draws"),
        (Some(6), Some(max.max_samples + 1), "max_samples"),
        (Some(6), Some(5), "draws must be at least modes"),
    ] {
        let reply = server
            .predict("cv", &with_modes("bad", modes, draws), Codec::Json)
            .await?;
        let err = reply
            .err()
            .ok_or_else(|| anyhow::anyhow!("{modes:?}/{draws:?} was served"))?;
        assert_eq!(err.code, ErrorCode::BadRequest, "{modes:?}/{draws:?}");
        assert!(
            err.message.contains(says),
            "{modes:?}/{draws:?}: {}",
            err.message
        );
    }
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_min_risk_rule_is_served_from_the_config() -> TestResult {
    let dir = tempfile::tempdir()?;
    let request = with_modes("r", Some(6), Some(60));
    let farthest = start_server(test_config(dir.path())).await?;
    let by_default = forecast(&farthest, "cv", &request, Codec::Json).await?;
    farthest.stop().await?;
    let mut config = test_config(dir.path());
    config.modes.rule = ClusterRule::MinRisk;
    let min_risk = start_server(config).await?;
    let f = forecast(&min_risk, "cv", &request, Codec::Json).await?;
    for (a, b) in f.agents.iter().zip(&by_default.agents) {
        assert_eq!(
            a.samples, b.samples,
            "the rule changes the reduction, not the draws"
        );
        assert_ne!(
            a.modes, b.modes,
            "{}: other centres than farthest-point",
            a.id
        );
        assert_confidences(a);
        assert_eq!(
            a.modes.len(),
            6,
            "{}: K filled from 60 distinct draws",
            a.id
        );
    }
    min_risk.stop().await
}
