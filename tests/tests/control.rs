//! The control queries: models, health and stats answer JSON, whatever the query's encoding.

use std::net::SocketAddr;
use std::time::Duration;

use neurosym_e2e::{
    crowd, install_model, install_reference, sgan_pooling_file, start_server, test_config,
};
use neurosym_proto::{Codec, Health, HealthStatus, ModelList, keys};
use neurosym_server::ServeConfig;
use neurosym_testkit::eventually;

type TestResult = anyhow::Result<()>;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn models_health_and_stats_answer_json() -> TestResult {
    let dir = tempfile::tempdir()?;
    install_reference(dir.path(), "zara1", &sgan_pooling_file())?;
    let server = start_server(test_config(dir.path())).await?;

    let list = server.models().await?;
    let names: Vec<&str> = list.models.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(
        names,
        ["cv", "fan", "speed-fan", "zara1"],
        "the built-in baselines and the file"
    );
    let cv = &list.models[0];
    assert_eq!(
        (cv.aliases.clone(), cv.file.clone(), cv.manifest.is_null()),
        (vec!["default".to_string()], None, true)
    );
    let zara = &list.models[3];
    assert_eq!(
        (
            zara.architecture.as_str(),
            zara.obs_len,
            zara.pred_len,
            zara.version.as_str()
        ),
        ("sgan", 8, 12, "SGAN-20VP-20")
    );
    assert!(
        zara.file
            .as_deref()
            .is_some_and(|f| f.ends_with("zara1.safetensors"))
    );
    assert_eq!(zara.manifest["variant"], "SGAN-20VP-20");
    assert!(list.rejected.is_empty());

    // Asked in bincode, answered in JSON.
    let reply = server
        .predict_raw(keys::MODELS, vec![1, 2, 3], Codec::Bincode.encoding())
        .await?;
    let (bytes, encoding) = reply.map_err(|_| anyhow::anyhow!("models answered an error"))?;
    assert_eq!(encoding, "application/json");
    let again: ModelList = serde_json::from_slice(&bytes)?;
    assert_eq!(again.models.len(), 4);

    let health = server.health().await?;
    assert_eq!(
        (
            health.status,
            health.zid.as_str(),
            health.models,
            health.workers
        ),
        (HealthStatus::Ok, server.zid.as_str(), 4, 2)
    );
    assert_eq!(health.queue_capacity, 256);

    for _ in 0..3 {
        server
            .predict("cv", &crowd("r", 2), Codec::Json)
            .await?
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    server
        .predict("nope", &crowd("r", 2), Codec::Json)
        .await?
        .expect_err("unknown model");
    let stats = server.stats().await?;
    assert_eq!((stats.requests.ok, stats.requests.unknown_model), (3, 1));
    assert!(stats.batches >= 1 && stats.latency_us.count == 3 && stats.inference_us.count >= 1);
    assert!(stats.latency_us.max >= stats.latency_us.p50);
    assert_eq!(stats.models.len(), 4, "cv, fan, speed-fan, zara1");
    let raw = server.stats_json().await?;
    assert_eq!(raw["model_reloads"]["ok"], 1, "{raw}");
    server.stop().await
}

/// `neurosym-server probe`'s library half, off the async workers (it is blocking std I/O).
async fn probe(addr: SocketAddr) -> anyhow::Result<Health> {
    tokio::task::spawn_blocking(move || neurosym_server::probe(addr, Duration::from_secs(2)))
        .await?
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn probe_answers_for_its_own_replica_and_reports_a_rejected_file() -> TestResult {
    let dir = tempfile::tempdir()?;
    let addr = std::net::TcpListener::bind("127.0.0.1:0")?.local_addr()?;
    let cfg = ServeConfig {
        probe_listen: Some(addr),
        ..test_config(dir.path())
    };
    let server = start_server(cfg).await?;
    let health = probe(addr).await?;
    assert_eq!(
        (health.status, health.zid.as_str(), health.models),
        (HealthStatus::Ok, server.zid.as_str(), 3),
        "the three built-in models"
    );

    install_model(dir.path(), "broken", b"not a model file")?;
    eventually("the probe reports the rejected file", || async {
        let health = probe(addr).await?;
        Ok((health.status == HealthStatus::Degraded).then_some(()))
    })
    .await?;

    server.stop().await?;
    assert!(
        probe(addr).await.is_err(),
        "a stopped server answers no probe"
    );
    Ok(())
}
