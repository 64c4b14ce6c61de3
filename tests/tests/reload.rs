//! Hot reload: new and changed files are served within a few polls with no failed query under
//! load; corrupt files are rejected while the old model serves on; deleted files unload their
//! model, while `default` falls back to `cv` and `cv` stays.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Parser;
use neurosym_e2e::{
    crowd_with, eventually, install_model, install_reference, sgan_plain_file, sgan_pooling_file,
    start_server, test_config, within,
};
use neurosym_proto::{Codec, ErrorCode, HealthStatus};
use neurosym_train::train_command::{TrainCommand, run as train};

type TestResult = anyhow::Result<()>;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn new_and_changed_files_are_served_without_failing_queries_under_load() -> TestResult {
    let dir = tempfile::tempdir()?;
    install_reference(dir.path(), "zara1", &sgan_pooling_file())?;
    let server = Arc::new(start_server(test_config(dir.path())).await?);

    let stop = Arc::new(AtomicBool::new(false));
    let mut load = tokio::task::JoinSet::new();
    for (i, codec) in [Codec::Bincode, Codec::Json].into_iter().enumerate() {
        let (server, stop) = (server.clone(), stop.clone());
        load.spawn(async move {
            let mut versions = Vec::new();
            let mut n = 0u64;
            while !stop.load(Ordering::Relaxed) {
                let s = crowd_with("steady", 3, 4, Some(n), None);
                let f = server
                    .predict("zara1", &s, codec)
                    .await?
                    .map_err(|e| anyhow::anyhow!("load {i} failed: {e}"))?;
                if versions.last() != Some(&f.model.version) {
                    versions.push(f.model.version);
                }
                n += 1;
            }
            anyhow::Ok(versions)
        });
    }
    tokio::time::sleep(std::time::Duration::from_millis(150)).await;
    // A `.tmp` file is never loaded, even when left behind.
    std::fs::write(
        dir.path().join("ghost.safetensors.tmp"),
        std::fs::read(sgan_plain_file())?,
    )?;
    std::fs::write(dir.path().join("notes.txt"), "not a model")?;
    // Swap zara1 for another version and add a new model, both written as .tmp then renamed.
    install_reference(dir.path(), "zara1", &sgan_plain_file())?;
    install_reference(dir.path(), "eth", &sgan_pooling_file())?;
    eventually("the new model and version", || async {
        let list = server.models().await?;
        let version = |name: &str| {
            list.models
                .iter()
                .find(|m| m.name == name)
                .map(|m| m.version.clone())
        };
        Ok(
            (version("zara1").as_deref() == Some("SGAN-20V-20") && version("eth").is_some())
                .then_some(()),
        )
    })
    .await?;
    let f = server
        .predict("eth", &crowd_with("new", 2, 2, Some(1), None), Codec::Json)
        .await?;
    assert_eq!(f.map_err(|e| anyhow::anyhow!("{e}"))?.model.name, "eth");
    tokio::time::sleep(std::time::Duration::from_millis(150)).await;
    stop.store(true, Ordering::Relaxed);
    while let Some(done) = within("the steady load", load.join_next()).await? {
        let versions = done??;
        assert_eq!(
            versions.last().map(String::as_str),
            Some("SGAN-20V-20"),
            "{versions:?}"
        );
    }
    let list = server.models().await?;
    assert!(
        list.models
            .iter()
            .all(|m| m.name != "ghost" && m.name != "notes")
    );
    assert!(list.rejected.is_empty(), "{:?}", list.rejected);
    let stats = server.stats_json().await?;
    assert_eq!(stats["requests"]["internal"], 0);
    assert_eq!(stats["model_reloads"]["ok"], 3, "{stats}");
    Arc::into_inner(server).expect("load done").stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn corrupt_files_are_rejected_and_the_old_model_serves_on() -> TestResult {
    let dir = tempfile::tempdir()?;
    install_reference(dir.path(), "zara1", &sgan_pooling_file())?;
    let server = start_server(test_config(dir.path())).await?;
    let good = std::fs::read(sgan_pooling_file())?;
    install_model(dir.path(), "zara1", &good[..good.len() / 2])?;
    install_model(dir.path(), "broken", b"definitely not safetensors")?;
    let rejected = eventually("both files rejected", || async {
        let list = server.models().await?;
        Ok((list.rejected.len() == 2).then_some(list.rejected))
    })
    .await?;
    assert!(
        rejected
            .iter()
            .any(|r| r.file.ends_with("zara1.safetensors")),
        "{rejected:?}"
    );
    assert!(rejected.iter().all(|r| !r.reason.is_empty()));
    let f = server
        .predict(
            "zara1",
            &crowd_with("r", 2, 2, Some(1), None),
            Codec::Bincode,
        )
        .await?;
    assert_eq!(
        f.map_err(|e| anyhow::anyhow!("{e}"))?.model.version,
        "SGAN-20VP-20",
        "the old model serves on"
    );
    let e = server
        .predict("broken", &crowd_with("r", 2, 2, None, None), Codec::Json)
        .await?;
    assert_eq!(
        e.map(|f| f.model.name).expect_err("never loaded").code,
        ErrorCode::UnknownModel
    );
    assert_eq!(server.health().await?.status, HealthStatus::Degraded);
    assert_eq!(server.stats_json().await?["model_reloads"]["error"], 2);
    // A rejected file is retried when it changes again.
    install_reference(dir.path(), "zara1", &sgan_plain_file())?;
    eventually("the fixed file loads", || async {
        let list = server.models().await?;
        let fixed = list
            .models
            .iter()
            .any(|m| m.name == "zara1" && m.version == "SGAN-20V-20");
        Ok((fixed && list.rejected.len() == 1).then_some(()))
    })
    .await?;
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn deleted_files_unload_but_default_and_cv_stay() -> TestResult {
    let dir = tempfile::tempdir()?;
    install_reference(dir.path(), "default", &sgan_pooling_file())?;
    install_reference(dir.path(), "zara1", &sgan_plain_file())?;
    install_reference(dir.path(), "cv", &sgan_plain_file())?;
    let server = start_server(test_config(dir.path())).await?;
    let scene = crowd_with("r", 2, 2, Some(1), None);
    let f = server
        .predict("default", &scene, Codec::Json)
        .await?
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    assert_eq!(
        (f.model.name.as_str(), f.model.version.as_str()),
        ("default", "SGAN-20VP-20")
    );
    let list = server.models().await?;
    assert!(
        list.rejected
            .iter()
            .any(|r| r.file.ends_with("cv.safetensors") && r.reason.contains("built-in")),
        "{list:?}"
    );

    for name in ["default", "zara1", "cv"] {
        std::fs::remove_file(dir.path().join(format!("{name}.safetensors")))?;
    }
    eventually("the models unloaded", || async {
        let list = server.models().await?;
        let names: Vec<String> = list.models.iter().map(|m| m.name.clone()).collect();
        Ok((names == ["cv", "fan", "speed-fan"] && list.rejected.is_empty()).then_some(()))
    })
    .await?;
    let f = server
        .predict("default", &scene, Codec::Bincode)
        .await?
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    assert_eq!(f.model.name, "cv", "default falls back to cv");
    let f = server
        .predict("cv", &scene, Codec::Bincode)
        .await?
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    assert_eq!(f.model.name, "cv");
    let e = server
        .predict("zara1", &scene, Codec::Json)
        .await?
        .map(|f| f.model.name)
        .expect_err("unloaded");
    assert_eq!(e.code, ErrorCode::UnknownModel);
    assert_eq!(server.stats_json().await?["model_reloads"]["unloaded"], 2);
    server.stop().await
}

/// `neurosym-train train` arguments, parsed as on the command line.
#[derive(Parser)]
struct TrainCli {
    #[command(subcommand)]
    command: TrainCommand,
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_model_the_trainer_writes_is_served_within_a_few_polls() -> TestResult {
    let dir = tempfile::tempdir()?;
    let run_dir = tempfile::tempdir()?;
    let server = start_server(test_config(dir.path())).await?;
    let data = neurosym_core::dataset::data_root(None);
    let out = dir.path().join("trained.safetensors");
    let argv = "train sgan --arch neurosym-sgan --dataset zara1 --pred-len 8 --iterations 4 --batch-size 4 \
                --best-k 2 --max-windows 16 --final-eval none --quiet";
    let mut argv: Vec<std::ffi::OsString> = argv.split_whitespace().map(Into::into).collect();
    argv.extend(["--out".into(), out.into_os_string()]);
    argv.extend(["--run-dir".into(), run_dir.path().as_os_str().to_owned()]);
    argv.extend(["--data-root".into(), data.into_os_string()]);
    let command = TrainCli::try_parse_from(argv)?.command;
    let outcome = tokio::task::spawn_blocking(move || train(&command)).await??;
    let version = neurosym_nets::model_file::read_model_file(&outcome.out)?
        .manifest
        .version;
    eventually("the trained model", || async {
        let list = server.models().await?;
        Ok(list
            .models
            .iter()
            .any(|m| m.name == "trained" && m.version == version)
            .then_some(()))
    })
    .await?;
    let f = server
        .predict(
            "trained",
            &crowd_with("trained", 3, 4, Some(1), None),
            Codec::Bincode,
        )
        .await?
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    assert_eq!((f.model.name.as_str(), f.horizon), ("trained", 8));
    assert!(
        f.agents
            .iter()
            .all(|a| a.samples.iter().flatten().flatten().all(|v| v.is_finite()))
    );
    server.stop().await
}
