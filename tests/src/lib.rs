//! Test helpers of the end-to-end suite: model files, scenes, and (re-exported) the shared
//! harness [`neurosym_testkit`]: a real `neurosym-server` on a loopback port, a zenoh client
//! session to it, bounded waits.

use std::path::{Path, PathBuf};

use anyhow::Context;
use neurosym_proto::{AgentTrack, Horizon, Observation, Snapshot, StampedPoint};
pub use neurosym_testkit::*;

pub mod python;

/// A released SGAN-20VP-20 checkpoint (ZARA1, pred 12) from the data root.
pub fn sgan_pooling_file() -> PathBuf {
    reference("sgan-20vp-20/zara1_12.safetensors")
}

/// A released SGAN-20V-20 checkpoint (ZARA1, pred 12): same shapes of input, another version.
pub fn sgan_plain_file() -> PathBuf {
    reference("sgan-20v-20/zara1_12.safetensors")
}

/// A file of SGAN's released models under the data root (`data/sgan-released`, or `NEUROSYM_DATA`).
fn reference(name: &str) -> PathBuf {
    use neurosym_core::dataset::{SGAN_RELEASED_DIR, data_root};
    data_root(None).join(SGAN_RELEASED_DIR).join(name)
}

/// A server of the released SGAN-20VP-20 as `zara1` ([`sgan_pooling_file`]) in a temporary
/// models folder (returned with it), on the test configuration as `tweak` changes it.
pub async fn sgan_server(
    tweak: impl FnOnce(&mut neurosym_server::ServeConfig),
) -> anyhow::Result<(TestServer, tempfile::TempDir)> {
    let dir = tempfile::tempdir()?;
    install_reference(dir.path(), "zara1", &sgan_pooling_file())?;
    let mut cfg = test_config(dir.path());
    tweak(&mut cfg);
    Ok((start_server(cfg).await?, dir))
}

/// Writes `bytes` as `dir/<name>.safetensors` the way the trainer does: a `.tmp` file, then a
/// rename, so the server never sees half a file.
pub fn install_model(dir: &Path, name: &str, bytes: &[u8]) -> anyhow::Result<()> {
    // The trainer's own writer: `<name>.safetensors.tmp`, fsync, rename.
    let target = dir.join(format!("{name}.safetensors"));
    neurosym_nets::model_file::write_atomically(&target, bytes)
        .with_context(|| format!("writing {}", target.display()))
}

/// Copies a reference checkpoint into `dir` as `<name>.safetensors`.
pub fn install_reference(dir: &Path, name: &str, file: &Path) -> anyhow::Result<()> {
    let bytes = std::fs::read(file).with_context(|| format!("reading {}", file.display()))?;
    install_model(dir, name, &bytes)
}

/// An agent walking at `(vx, vy)` m/s, observed every `dt` s at `points` points ending at `stamp`.
pub fn walker(
    id: &str,
    start: [f64; 2],
    velocity: [f64; 2],
    points: usize,
    dt: f64,
    stamp: f64,
) -> AgentTrack {
    let history = (0..points)
        .map(|i| {
            let back = (points - 1 - i) as f64 * dt;
            let t = stamp - back;
            let elapsed = i as f64 * dt;
            StampedPoint {
                t,
                x: start[0] + velocity[0] * elapsed,
                y: start[1] + velocity[1] * elapsed,
            }
        })
        .collect();
    AgentTrack {
        id: id.to_string(),
        kind: Default::default(),
        history,
    }
}

/// A snapshot of `n` agents walking side by side, 8 points at 0.4 s ending at `stamp` 10.0.
pub fn crowd(request_id: &str, n: usize) -> Snapshot {
    let agents = (0..n)
        .map(|i| {
            let y = i as f64 * 0.8;
            let vx = if i % 2 == 0 { 1.2 } else { -1.0 };
            walker(
                &format!("p{i}"),
                [if vx > 0.0 { 0.0 } else { 8.0 }, y],
                [vx, 0.1],
                8,
                0.4,
                10.0,
            )
        })
        .collect();
    Snapshot::new(request_id, 10.0, "map", agents)
}

/// `crowd` with explicit samples, seed and horizon.
pub fn crowd_with(
    request_id: &str,
    n: usize,
    samples: u32,
    seed: Option<u64>,
    horizon: Option<Horizon>,
) -> Snapshot {
    let mut s = crowd(request_id, n);
    s.options.samples = Some(samples);
    s.options.seed = seed;
    s.options.horizon = horizon;
    s
}

/// The rows of the ZARA1 test sequence (`data/eth_ucy/zara1/test/crowds_zara01.txt`).
pub fn zara1_test_rows() -> anyhow::Result<Vec<neurosym_core::dataset::Row>> {
    use neurosym_core::dataset::{EthUcyScene, Split, data_root, read_eth_ucy};
    let dir = EthUcyScene::Zara1.split_dir(&data_root(None), Split::Test);
    let path = dir.join("crowds_zara01.txt");
    read_eth_ucy(&path).with_context(|| format!("reading {}", path.display()))
}

/// A client of the library over the test server's session (bincode, 10 s timeout).
pub async fn library_client(server: &TestServer) -> anyhow::Result<neurosym_client::Client> {
    let opts = neurosym_client::ClientOptions {
        timeout: std::time::Duration::from_secs(10),
        discovery: false,
        ..neurosym_client::ClientOptions::default()
    };
    Ok(neurosym_client::Client::new(server.client.clone(), opts).await?)
}

/// The agents of frame `i` of a replay, each with every point it has in frames `0..=i` (stamps
/// through `stamp`: how the server reads them back): the history a stream or ROS 2 topic keeps
/// when its history and timeout are longer than the replay.
pub fn replay_tracks(
    frames: &[Observation],
    i: usize,
    stamp: impl Fn(f64) -> f64,
) -> Vec<AgentTrack> {
    frames[i]
        .agents
        .iter()
        .map(|a| AgentTrack {
            id: a.id.clone(),
            kind: a.kind,
            history: frames[..=i]
                .iter()
                .filter_map(|f| {
                    let b = f.agents.iter().find(|b| b.id == a.id)?;
                    Some(StampedPoint {
                        t: stamp(f.stamp),
                        x: b.x,
                        y: b.y,
                    })
                })
                .collect(),
        })
        .collect()
}
