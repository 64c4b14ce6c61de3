//! The `neurosym` binary against an in-process server: `predict` (table, JSON, exit codes),
//! `models`, `health`, `stats`, and a short `load` run; and `load` with no server.

#![allow(clippy::unwrap_used)]

mod support;

use neurosym_proto::{Codec, Forecast};
use support::{neurosym, start_cv_server, zenoh_flags};

type TestResult = anyhow::Result<()>;

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

async fn run(args: &[&str], endpoint: &str) -> anyhow::Result<std::process::Output> {
    let flags = zenoh_flags(endpoint);
    let mut all: Vec<&str> = args.to_vec();
    all.extend(flags.iter().map(String::as_str));
    neurosym(&all).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn predict_prints_forecasts_and_maps_exit_codes() -> TestResult {
    let server = start_cv_server().await?;
    let ep = server.endpoint.clone();
    let out = run(&["predict", "--scene", "examples/scene-crossing.json"], &ep).await?;
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    assert!(
        table.starts_with("forecast crossing-1 by cv 1: 12 steps of 0.4 s, 20 sample(s)"),
        "{table}"
    );
    for agent in ["ped-east", "ped-north", "ped-waiting", "ped-west"] {
        assert!(table.contains(agent), "{table}");
    }
    let out = run(
        &[
            "predict",
            "--scene",
            "examples/scene-short-history.json",
            "--codec",
            "json",
            "--format",
            "json",
            "--samples",
            "3",
            "--horizon",
            "4",
            "--seed",
            "9",
        ],
        &ep,
    )
    .await?;
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let forecast: Forecast = Codec::Json.decode(&out.stdout, &Default::default())?;
    assert_eq!(forecast.horizon, 4);
    assert_eq!(forecast.agents[0].samples.len(), 3);
    assert!(forecast.warnings.iter().any(|w| w.code == "short_history"));
    // A server error reply: exit 1, and the server's message.
    let out = run(
        &[
            "predict",
            "--scene",
            "examples/scene-crossing.json",
            "--model",
            "nosuch",
        ],
        &ep,
    )
    .await?;
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("unknown_model"),
        "{}",
        text(&out.stderr)
    );
    // A missing file: exit 2.
    let out = run(&["predict", "--scene", "examples/no-such-scene.json"], &ep).await?;
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("no-such-scene.json"),
        "{}",
        text(&out.stderr)
    );
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn control_commands_print_the_replicas() -> TestResult {
    let server = start_cv_server().await?;
    let ep = server.endpoint.clone();
    let out = run(&["models"], &ep).await?;
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).lines().any(|l| l.starts_with("cv ")),
        "{}",
        text(&out.stdout)
    );
    let out = run(&["health", "--format", "json"], &ep).await?;
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let health: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    let zid = health[0]["zid"].as_str().unwrap().to_string();
    assert_eq!(health[0]["status"], "ok");
    let out = run(&["stats", "--zid", &zid], &ep).await?;
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).starts_with(&format!("replica {zid}")),
        "{}",
        text(&out.stdout)
    );
    let out = run(&["stats", "--format", "json"], &ep).await?;
    let all: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    assert_eq!(all.as_array().map(Vec::len), Some(1));
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn load_runs_a_bounded_closed_loop() -> TestResult {
    let server = start_cv_server().await?;
    let out = run(
        &[
            "load",
            "--concurrency",
            "2",
            "--requests",
            "30",
            "--duration",
            "10",
            "--warmup",
            "0",
            "--model",
            "cv",
            "--samples",
            "5",
            "--format",
            "json",
        ],
        &server.endpoint,
    )
    .await?;
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    assert_eq!(report["sent"], 30);
    assert_eq!(report["ok"], 30);
    assert_eq!(report["run"]["mode"], "closed");
    assert_eq!(report["server"]["requests"]["ok"], 30);
    let out = run(
        &[
            "load",
            "--rate",
            "50",
            "--duration",
            "0.4",
            "--warmup",
            "0",
            "--model",
            "cv",
        ],
        &server.endpoint,
    )
    .await?;
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    assert!(table.contains("open loop at 50/s"), "{table}");
    assert!(table.contains("sent 20, answered 20"), "{table}");
    assert!(table.contains("errors: none"), "{table}");
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn load_without_a_server_fails_clearly() -> TestResult {
    let nowhere = support::free_endpoint()?;
    let out = run(&["load", "--duration", "1", "--warmup", "0"], &nowhere).await?;
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("no neurosym server found"),
        "{}",
        text(&out.stderr)
    );
    // Usage errors are exit 2 too, and the hard caps are enforced.
    let out = neurosym(&["load", "--duration", "7200"]).await?;
    assert_eq!(out.status.code(), Some(2));
    let out = neurosym(&["load", "--requests", "20000000"]).await?;
    assert_eq!(out.status.code(), Some(2));
    let out = neurosym(&["load", "--rate", "10", "--concurrency", "2"]).await?;
    assert_eq!(out.status.code(), Some(2));
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn load_writes_its_scenes_without_a_server() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("scenes.json");
    let file = path.to_str().unwrap();
    let nowhere = support::free_endpoint()?;
    let scene_args = ["--agents", "7", "--scenes", "3", "--seed", "5"];
    let args = [&["load"][..], &scene_args, &["--write-scenes", file]].concat();
    let out = run(&args, &nowhere).await?;
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let written: Vec<neurosym_proto::Snapshot> = serde_json::from_slice(&std::fs::read(&path)?)?;
    let expected = neurosym_client::load::scene::synthetic_scenes(7, 5, 3);
    assert_eq!(written, expected);
    Ok(())
}

/// Constant velocity by hand: the last observed step, repeated (the oracle for `score`).
fn cv_rollout(w: &neurosym_core::window::SceneWindow, obs: usize, pred: usize) -> Vec<[f64; 2]> {
    let p = w.num_agents();
    let mut out = vec![[0.0; 2]; pred * p];
    for a in 0..p {
        let (last, prev) = (w.pos(obs - 1, a), w.pos(obs - 2, a));
        for t in 0..pred {
            let k = (t + 1) as f64;
            out[t * p + a] = [
                last[0] + k * (last[0] - prev[0]),
                last[1] + k * (last[1] - prev[1]),
            ];
        }
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn score_through_the_server_equals_the_offline_metrics() -> TestResult {
    use neurosym_client::cli::score::{TracksFormat, read_windows};
    use neurosym_core::metrics::{Evaluation, Protocol, window_errors};

    let tracks =
        neurosym_core::dataset::data_root(None).join("eth_ucy/zara1/test/crowds_zara01.txt");
    let pred = 8;
    let windows = read_windows(&tracks, TracksFormat::EthUcy, pred)?;
    assert!(windows.len() > 100, "{} windows", windows.len());
    let mut expected = Evaluation::new(Protocol::Scene, pred);
    for w in &windows {
        let gt = w.tail(8);
        expected.add(&window_errors(
            &cv_rollout(w, 8, pred),
            gt,
            1,
            pred,
            w.num_agents(),
        ));
    }
    let expected = expected.summary();

    let server = start_cv_server().await?;
    let tracks_arg = tracks.display().to_string();
    let args = [
        "score",
        "--tracks",
        &tracks_arg,
        "--models",
        "cv",
        "--samples",
        "1",
        "--pred-len",
        "8",
        "--format",
        "json",
    ];
    let out = run(&args, &server.endpoint).await?;
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let scores: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    let got = &scores[0];
    assert_eq!(got["model"], "cv");
    assert_eq!(got["samples"], 1);
    assert_eq!(got["n_windows"], windows.len());
    for (key, want) in [("ade", expected.ade), ("fde", expected.fde)] {
        let g = got[key].as_f64().unwrap();
        assert!((g - want).abs() < 1e-9, "{key}: served {g}, offline {want}");
    }

    // A file with no window is a clear error (exit 2), not an empty score.
    let dir = tempfile::tempdir()?;
    let empty = dir.path().join("short.txt");
    std::fs::write(&empty, "0 1 0.0 0.0\n10 1 0.4 0.0\n")?;
    let empty_arg = empty.display().to_string();
    let out = run(
        &["score", "--tracks", &empty_arg, "--models", "cv"],
        &server.endpoint,
    )
    .await?;
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("has no window"),
        "{}",
        text(&out.stderr)
    );
    server.stop().await
}

#[test]
fn score_reads_the_jrdb_cafe_as_windows() -> TestResult {
    use neurosym_client::cli::score::{TracksFormat, read_windows};
    let cafe = neurosym_core::dataset::data_root(None).join("jrdb/bytes-cafe-2019-02-07_0.csv");
    let windows = read_windows(&cafe, TracksFormat::Jrdb, 12)?;
    assert!(!windows.is_empty());
    assert!(
        windows
            .iter()
            .all(|w| w.num_agents() >= 2 && w.seq_len() == 20)
    );
    Ok(())
}
