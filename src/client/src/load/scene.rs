//! The scenes a load run sends: synthetic walkers (deterministic by seed), or windows of an
//! ETH/UCY test split replayed as snapshots.
//!
//! A synthetic agent walks at a constant speed drawn from 1.0–1.5 m/s (typical preferred
//! walking speeds) with a small random turn every step, observed at 8 points 0.4 s apart:
//! the shape of the ETH/UCY data the models are trained on.

use std::path::Path;

use neurosym_core::dataset::{EthUcyScene, Split};
use neurosym_core::rng::Rng;
use neurosym_core::window::{SceneWindow, WindowConfig, WindowSet};
use neurosym_proto::{AgentTrack, Snapshot, StampedPoint};

/// Observed points per synthetic or replayed agent.
pub const OBS_POINTS: usize = 8;

/// Seconds between two observed points (ETH/UCY's 2.5 Hz).
pub const TIME_STEP: f64 = 0.4;

/// Range of walking speeds, m/s.
pub const SPEED_RANGE: (f64, f64) = (1.0, 1.5);

/// Standard deviation of the heading change per step, radians (about 3°).
pub const HEADING_NOISE: f64 = 0.05;

/// Half the side of the square the agents start in, metres.
const HALF_AREA: f64 = 10.0;

/// The `frame_id` of generated snapshots.
const FRAME: &str = "map";

/// The stamp of every generated snapshot: the time of its last observed point.
const STAMP: f64 = (OBS_POINTS - 1) as f64 * TIME_STEP;

/// Synthetic scene `index` of `agents` walkers for `seed`: the same arguments always give
/// the same scene, and each index draws from its own random stream.
pub fn synthetic_scene(agents: usize, seed: u64, index: u64) -> Snapshot {
    let mut rng = Rng::with_stream(seed, index);
    let tracks = (0..agents)
        .map(|a| {
            let mut x = rng.uniform(-HALF_AREA, HALF_AREA);
            let mut y = rng.uniform(-HALF_AREA, HALF_AREA);
            let mut heading = rng.uniform(0.0, std::f64::consts::TAU);
            let speed = rng.uniform(SPEED_RANGE.0, SPEED_RANGE.1);
            let history = (0..OBS_POINTS)
                .map(|k| {
                    if k > 0 {
                        heading += HEADING_NOISE * rng.normal();
                        x += speed * TIME_STEP * heading.cos();
                        y += speed * TIME_STEP * heading.sin();
                    }
                    StampedPoint {
                        t: k as f64 * TIME_STEP,
                        x,
                        y,
                    }
                })
                .collect();
            AgentTrack {
                id: format!("a{a}"),
                kind: Default::default(),
                history,
            }
        })
        .collect();
    Snapshot::new(format!("synthetic-{index}"), STAMP, FRAME, tracks)
}

/// `count` synthetic scenes (indices `0..count`).
pub fn synthetic_scenes(agents: usize, seed: u64, count: usize) -> Vec<Snapshot> {
    (0..count as u64)
        .map(|i| synthetic_scene(agents, seed, i))
        .collect()
}

/// The windows of the test split of `scene` under the data `root` as snapshots (their
/// first [`OBS_POINTS`] frames), at most `limit` of them, spread evenly over the split.
pub fn replay_scenes(
    root: &Path,
    scene: EthUcyScene,
    limit: usize,
) -> neurosym_core::Result<Vec<Snapshot>> {
    let set = WindowSet::eth_ucy(root, scene, Split::Test, WindowConfig::sgan(12))?;
    let n = set.windows.len();
    let take = limit.clamp(1, n.max(1));
    Ok((0..take)
        .filter_map(|i| set.windows.get(i * n / take))
        .map(|w| window_snapshot(scene.name(), w))
        .collect())
}

/// The observed part of one window as a snapshot: frame `k` at `t = k · 0.4 s`.
pub fn window_snapshot(scene: &str, window: &SceneWindow) -> Snapshot {
    let obs = OBS_POINTS.min(window.seq_len());
    let agents = window
        .agent_ids
        .iter()
        .enumerate()
        .map(|(a, id)| AgentTrack {
            id: format!("p{id}"),
            kind: Default::default(),
            history: (0..obs)
                .map(|k| {
                    let [x, y] = window.pos(k, a);
                    StampedPoint {
                        t: k as f64 * TIME_STEP,
                        x,
                        y,
                    }
                })
                .collect(),
        })
        .collect();
    let stamp = obs.saturating_sub(1) as f64 * TIME_STEP;
    Snapshot::new(
        format!("{scene}-{}-{}", window.source, window.start_frame),
        stamp,
        FRAME,
        agents,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synthetic_scenes_are_deterministic_by_seed() {
        assert_eq!(synthetic_scene(5, 7, 3), synthetic_scene(5, 7, 3));
        assert_ne!(synthetic_scene(5, 7, 3), synthetic_scene(5, 8, 3));
        assert_ne!(synthetic_scene(5, 7, 3), synthetic_scene(5, 7, 4));
        assert_eq!(synthetic_scenes(2, 1, 4)[2], synthetic_scene(2, 1, 2));
    }

    #[test]
    fn synthetic_walkers_have_plausible_speeds_and_times() {
        for scene in synthetic_scenes(20, 42, 10) {
            assert_eq!(scene.agents.len(), 20);
            assert_eq!(scene.stamp, 7.0 * TIME_STEP);
            for agent in &scene.agents {
                let h = &agent.history;
                assert_eq!(h.len(), OBS_POINTS);
                assert_eq!(h.last().map(|p| p.t), Some(scene.stamp));
                for pair in h.windows(2) {
                    let dt = pair[1].t - pair[0].t;
                    assert!((dt - TIME_STEP).abs() < 1e-9);
                    let v = (pair[1].x - pair[0].x).hypot(pair[1].y - pair[0].y) / dt;
                    assert!((0.99..=1.51).contains(&v), "speed {v} m/s");
                }
                // Small heading noise: over 7 steps the track bends only a little.
                let chord = (h[7].x - h[0].x).hypot(h[7].y - h[0].y);
                let path: f64 = h
                    .windows(2)
                    .map(|p| (p[1].x - p[0].x).hypot(p[1].y - p[0].y))
                    .sum();
                assert!(chord > 0.9 * path, "chord {chord} vs path {path}");
            }
        }
    }

    #[test]
    fn replayed_windows_become_snapshots() -> Result<(), Box<dyn std::error::Error>> {
        let root = neurosym_core::dataset::data_root(None);
        let scenes = replay_scenes(&root, EthUcyScene::Zara1, 16)?;
        assert_eq!(scenes.len(), 16);
        for s in &scenes {
            assert!(s.agents.len() >= 2, "SGAN windows keep scenes of 2+ agents");
            for a in &s.agents {
                assert_eq!(a.history.len(), OBS_POINTS);
                assert_eq!(a.history.last().map(|p| p.t), Some(s.stamp));
            }
        }
        assert_ne!(scenes[0], scenes[15]);
        Ok(())
    }
}
