//! Social-GAN scene windows (`sgan/data/trajectories.py::TrajectoryDataset` @691231e).
//!
//! Per file: the sorted unique frame ids are the time axis (consecutive ids are consecutive steps);
//! a window is `seq_len = obs_len + pred_len` consecutive frames starting at every `skip`-th frame;
//! an agent is kept if it is present at the window's first and last frame (and, a check Social-GAN
//! lacks but its data never needs, at every frame in between); a window is kept if more than
//! `min_ped` agents are kept. Coordinates are rounded to 4 decimals (numpy `around`, ties to even),
//! displacements are computed in f64 inside the window (`rel[0] = 0`). Agents are ordered by id.

use std::path::{Path, PathBuf};

use crate::dataset::{EthUcyScene, Row, Split, read_eth_ucy};
use crate::track::Point;
use crate::{Error, Result};

/// How windows are cut.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WindowConfig {
    /// Observed steps (8 = 3.2 s at 2.5 Hz).
    pub obs_len: usize,
    /// Predicted steps (8 or 12).
    pub pred_len: usize,
    /// Stride between window starts, in frames.
    pub skip: usize,
    /// A window is kept if it has strictly more than this many agents (Social GAN: 1).
    pub min_ped: usize,
    /// Summed squared residual of a quadratic fit above which a future track is non-linear.
    pub nonlinear_threshold: f64,
}

impl Default for WindowConfig {
    fn default() -> Self {
        Self {
            obs_len: 8,
            pred_len: 12,
            skip: 1,
            min_ped: 1,
            nonlinear_threshold: 0.002,
        }
    }
}

impl WindowConfig {
    /// Social GAN's windows for a prediction length (obs 8, skip 1, min_ped 1).
    pub fn sgan(pred_len: usize) -> Self {
        Self {
            pred_len,
            ..Self::default()
        }
    }

    /// `obs_len + pred_len`.
    pub fn seq_len(&self) -> usize {
        self.obs_len + self.pred_len
    }

    pub(crate) fn check(&self) -> Result<()> {
        if self.obs_len < 2 || self.pred_len == 0 || self.skip == 0 {
            return Err(Error::InvalidArgument(format!(
                "window needs obs_len >= 2, pred_len >= 1, skip >= 1 (got {}, {}, {})",
                self.obs_len, self.pred_len, self.skip
            )));
        }
        Ok(())
    }
}

/// One scene window: `seq_len` frames, `P` agents present throughout.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneWindow {
    /// Index of the source file in [`WindowSet::files`].
    pub source: usize,
    /// Frame id of the first frame.
    pub start_frame: i64,
    /// Agent ids in tensor order (ascending).
    pub agent_ids: Vec<i64>,
    /// Absolute positions, time-major: index `t * P + agent`, `seq_len * P` points.
    pub positions: Vec<Point>,
    /// Per agent: the future (last `pred_len` points) is non-linear (Social GAN's `non_linear_ped`).
    pub non_linear: Vec<bool>,
}

impl SceneWindow {
    /// Number of agents `P`.
    pub fn num_agents(&self) -> usize {
        self.agent_ids.len()
    }

    /// Number of frames.
    pub fn seq_len(&self) -> usize {
        self.positions.len() / self.agent_ids.len().max(1)
    }

    /// Position of `agent` at frame `t`.
    pub fn pos(&self, t: usize, agent: usize) -> Point {
        self.positions[t * self.num_agents() + agent]
    }

    /// Displacement of `agent` from frame `t − 1` to `t` (zero at `t = 0`), in f64.
    pub fn rel(&self, t: usize, agent: usize) -> Point {
        if t == 0 {
            return [0.0, 0.0];
        }
        let (a, b) = (self.pos(t - 1, agent), self.pos(t, agent));
        [b[0] - a[0], b[1] - a[1]]
    }

    /// Positions of the first `len` frames (time-major, `len * P` points).
    pub fn head(&self, len: usize) -> &[Point] {
        &self.positions[..len * self.num_agents()]
    }

    /// Positions from frame `from` on (time-major).
    pub fn tail(&self, from: usize) -> &[Point] {
        &self.positions[from * self.num_agents()..]
    }
}

/// All windows of a set of files.
#[derive(Debug, Clone)]
pub struct WindowSet {
    /// How the windows were cut.
    pub config: WindowConfig,
    /// The source files, in reading order.
    pub files: Vec<PathBuf>,
    /// The windows, by file then start frame.
    pub windows: Vec<SceneWindow>,
}

impl WindowSet {
    /// Windows of one leave-one-out split of an ETH/UCY scene under `root`.
    pub fn eth_ucy(
        root: &Path,
        scene: EthUcyScene,
        split: Split,
        config: WindowConfig,
    ) -> Result<Self> {
        Self::from_files(scene.split_files(root, split)?, config)
    }

    /// Windows of the given files, in that order.
    pub fn from_files(files: Vec<PathBuf>, config: WindowConfig) -> Result<Self> {
        config.check()?;
        let mut windows = Vec::new();
        for (source, file) in files.iter().enumerate() {
            let rows = read_eth_ucy(file)?;
            windows.extend(windows_from_rows(&rows, &config, source));
        }
        Ok(Self {
            config,
            files,
            windows,
        })
    }

    /// Total agent-windows (Social GAN's `num_ped`).
    pub fn num_agents(&self) -> usize {
        self.windows.iter().map(SceneWindow::num_agents).sum()
    }
}

/// numpy's `around(x, 4)`: multiply, round half to even, divide.
pub fn round4(x: f64) -> f64 {
    (x * 1e4).round_ties_even() / 1e4
}

/// Cuts the windows of one file's rows (any row order; rows of a frame keep their file order).
pub fn windows_from_rows(rows: &[Row], config: &WindowConfig, source: usize) -> Vec<SceneWindow> {
    let seq_len = config.seq_len();
    let mut frames: Vec<i64> = rows.iter().map(|r| r.frame).collect();
    frames.sort_unstable();
    frames.dedup();
    // Rows grouped by frame index, in file order within a frame.
    let mut by_frame: Vec<Vec<&Row>> = vec![Vec::new(); frames.len()];
    for r in rows {
        if let Ok(i) = frames.binary_search(&r.frame) {
            by_frame[i].push(r);
        }
    }
    let f = frames.len() as i64;
    let skip = config.skip as i64;
    // ceil((F - seq_len + 1) / skip), as Python's math.ceil on a float (may be <= 0).
    let num = f - seq_len as i64 + 1;
    let num_sequences = if num > 0 {
        (num + skip - 1) / skip
    } else {
        num / skip
    };
    let stop = num_sequences * skip + 1; // Python range(0, stop, skip)
    let mut out = Vec::new();
    let mut idx = 0i64;
    let mut entries: Vec<(i64, usize, f64, f64)> = Vec::new();
    while idx < stop {
        let start = idx as usize;
        let end = (start + seq_len).min(frames.len());
        entries.clear();
        for (fi, frame_rows) in by_frame.iter().enumerate().take(end).skip(start) {
            for r in frame_rows {
                entries.push((r.ped, fi - start, round4(r.x), round4(r.y)));
            }
        }
        entries.sort_by_key(|e| e.0); // stable: frame order kept within a pedestrian
        let mut agent_ids = Vec::new();
        let mut tracks: Vec<Vec<Point>> = Vec::new();
        let mut i = 0;
        while i < entries.len() {
            let ped = entries[i].0;
            let mut j = i;
            while j < entries.len() && entries[j].0 == ped {
                j += 1;
            }
            let group = &entries[i..j];
            let (first, last) = (group[0].1, group[group.len() - 1].1);
            // Social GAN: pad_end - pad_front == seq_len; plus a row-count check (no gaps).
            if first == 0 && last + 1 == seq_len && group.len() == seq_len {
                agent_ids.push(ped);
                tracks.push(group.iter().map(|e| [e.2, e.3]).collect());
            }
            i = j;
        }
        if agent_ids.len() > config.min_ped {
            let p = agent_ids.len();
            let mut positions = vec![[0.0; 2]; seq_len * p];
            for (a, track) in tracks.iter().enumerate() {
                for (t, pt) in track.iter().enumerate() {
                    positions[t * p + a] = *pt;
                }
            }
            let non_linear = tracks
                .iter()
                .map(|tr| {
                    quadratic_residual(&tr[seq_len - config.pred_len..])
                        >= config.nonlinear_threshold
                })
                .collect();
            out.push(SceneWindow {
                source,
                start_frame: frames[start],
                agent_ids,
                positions,
                non_linear,
            });
        }
        idx += skip;
    }
    out
}

/// Summed squared residuals of least-squares quadratic fits of x(t) and y(t), t = 0..n−1
/// (numpy `polyfit(t, v, 2, full=True)[1]`, x plus y).
pub fn quadratic_residual(points: &[Point]) -> f64 {
    let n = points.len();
    if n <= 3 {
        return 0.0; // a quadratic interpolates three points exactly
    }
    let mean = (n - 1) as f64 / 2.0;
    // Orthogonal basis on centred t: 1, u, u^2 - c, with c = mean(u^2), so the fit is three projections.
    let us: Vec<f64> = (0..n).map(|i| i as f64 - mean).collect();
    let c = us.iter().map(|u| u * u).sum::<f64>() / n as f64;
    let q: Vec<f64> = us.iter().map(|u| u * u - c).collect();
    let uu: f64 = us.iter().map(|u| u * u).sum();
    let qq: f64 = q.iter().map(|v| v * v).sum();
    let mut total = 0.0;
    for axis in 0..2 {
        let v: Vec<f64> = points.iter().map(|p| p[axis]).collect();
        let a = v.iter().sum::<f64>() / n as f64;
        let b = v.iter().zip(&us).map(|(y, u)| y * u).sum::<f64>() / uu;
        let d = v.iter().zip(&q).map(|(y, w)| y * w).sum::<f64>() / qq;
        total += v
            .iter()
            .enumerate()
            .map(|(i, y)| (y - a - b * us[i] - d * q[i]).powi(2))
            .sum::<f64>();
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::test_data_root;

    fn row(frame: i64, ped: i64, x: f64, y: f64) -> Row {
        Row { frame, ped, x, y }
    }

    #[test]
    fn agent_must_span_the_whole_window() {
        // 4 frames, seq_len 3 (obs 2, pred 1): windows start at frames 0, 10 (and a short one at 20).
        // ped 1 everywhere, ped 2 frames 0..20, ped 3 only frames 10..30.
        let mut rows = Vec::new();
        for (k, f) in [0, 10, 20, 30].into_iter().enumerate() {
            rows.push(row(f, 1, k as f64, 0.0));
            if f <= 20 {
                rows.push(row(f, 2, 0.0, k as f64));
            }
            if f >= 10 {
                rows.push(row(f, 3, 5.0, k as f64));
            }
        }
        let cfg = WindowConfig {
            obs_len: 2,
            pred_len: 1,
            ..WindowConfig::default()
        };
        let w = windows_from_rows(&rows, &cfg, 0);
        assert_eq!(w.len(), 2);
        assert_eq!(w[0].start_frame, 0);
        assert_eq!(w[0].agent_ids, vec![1, 2]);
        assert_eq!(w[1].start_frame, 10);
        // ped 2 is absent at frame 30, the last frame of the second window.
        assert_eq!(w[1].agent_ids, vec![1, 3]);
        // time-major layout and displacements: ped 3 at frame 30 (third frame of the window)
        assert_eq!(w[1].pos(2, 1), [5.0, 3.0]);
        assert_eq!(w[1].rel(0, 0), [0.0, 0.0]);
        assert_eq!(w[1].rel(2, 0), [1.0, 0.0]);
    }

    #[test]
    fn min_ped_drops_single_agent_windows_and_gaps_drop_agents() {
        let mut rows = Vec::new();
        for f in [0, 10, 20] {
            rows.push(row(f, 1, 0.0, 0.0));
        }
        // ped 2 present at frames 0 and 20 only: spans the window but has a gap.
        rows.push(row(0, 2, 1.0, 1.0));
        rows.push(row(20, 2, 1.0, 1.0));
        let cfg = WindowConfig {
            obs_len: 2,
            pred_len: 1,
            ..WindowConfig::default()
        };
        assert!(windows_from_rows(&rows, &cfg, 0).is_empty());
    }

    #[test]
    fn coordinates_are_rounded_to_four_decimals_half_even() {
        assert_eq!(round4(1.23456), 1.2346);
        assert_eq!(round4(-0.00004), 0.0);
        assert_eq!(round4(13.4487205051), 13.4487);
    }

    #[test]
    fn too_few_frames_give_no_windows() {
        let rows = vec![row(0, 1, 0.0, 0.0), row(0, 2, 1.0, 0.0)];
        assert!(windows_from_rows(&rows, &WindowConfig::sgan(12), 0).is_empty());
    }

    #[test]
    fn quadratic_residual_is_zero_for_parabolas_and_positive_otherwise() {
        let parabola: Vec<Point> = (0..12)
            .map(|t| {
                let t = t as f64;
                [1.0 + 0.5 * t - 0.1 * t * t, 3.0 * t]
            })
            .collect();
        assert!(quadratic_residual(&parabola) < 1e-18);
        // A zig-zag: residual of x over t = 0..3 with values 0, 1, 0, 1.
        // Least-squares quadratic on 4 points leaves the cubic component: the orthonormal cubic
        // (-1, 3, -3, 1)/sqrt(20) has projection 4/sqrt(20) on (0, 1, 0, 1), squared 16/20 = 0.8.
        let zig: Vec<Point> = [0.0, 1.0, 0.0, 1.0].iter().map(|&x| [x, 0.0]).collect();
        assert!((quadratic_residual(&zig) - 0.8).abs() < 1e-12);
    }

    #[test]
    fn real_test_splits_match_published_window_counts() -> Result<()> {
        let root = test_data_root();
        // shared/spec/anchors.md §1 (pred 12) and the released-model README (pred 8).
        let expected12 = [
            (EthUcyScene::Eth, 70, 181),
            (EthUcyScene::Hotel, 301, 1053),
            (EthUcyScene::Univ, 947, 24334),
            (EthUcyScene::Zara1, 602, 2253),
            (EthUcyScene::Zara2, 921, 5833),
        ];
        for (scene, windows, agents) in expected12 {
            let set = WindowSet::eth_ucy(&root, scene, Split::Test, WindowConfig::sgan(12))?;
            assert_eq!(
                (set.windows.len(), set.num_agents()),
                (windows, agents),
                "{scene} pred 12"
            );
        }
        let set = WindowSet::eth_ucy(&root, EthUcyScene::Eth, Split::Test, WindowConfig::sgan(8))?;
        assert_eq!((set.windows.len(), set.num_agents()), (195, 614));
        let set = WindowSet::eth_ucy(
            &root,
            EthUcyScene::Zara1,
            Split::Test,
            WindowConfig::sgan(8),
        )?;
        assert_eq!((set.windows.len(), set.num_agents()), (702, 2875));
        // Golden file metadata: the first zara1 windows start at frames 0, 10, 20 with ids [1,2,3,4,5,6,8].
        let z = WindowSet::eth_ucy(
            &root,
            EthUcyScene::Zara1,
            Split::Test,
            WindowConfig::sgan(12),
        )?;
        assert_eq!(z.windows[0].agent_ids, vec![1, 2, 3, 4, 5, 6, 8]);
        assert_eq!(z.windows[2].agent_ids, vec![1, 2, 3, 4, 5, 6, 8, 9]);
        assert_eq!(z.windows[2].start_frame, 20);
        // ETH pred 8: the first kept window starts at frame 830 with peds [2, 3].
        let e = WindowSet::eth_ucy(&root, EthUcyScene::Eth, Split::Test, WindowConfig::sgan(8))?;
        assert_eq!(
            (e.windows[0].start_frame, e.windows[0].agent_ids.clone()),
            (830, vec![2, 3])
        );
        Ok(())
    }
}
