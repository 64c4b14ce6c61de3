//! The DA-RNN windows cut from a cluster (spec §8.6; the layout is in the parent module's docs)
//! and their chronological split.

use super::Cluster;
use crate::track::Point;

/// One DA-RNN sample (spec §8.6). All arrays are `f32`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusterWindow {
    /// Centre id.
    pub centre_id: i64,
    /// First frame r.
    pub start: usize,
    /// Series, (N = 2·n*, T): x of members, then y of members.
    pub x: Vec<f32>,
    /// Alpha, (N, T).
    pub alpha: Vec<f32>,
    /// Mask, (N): 1 for real members, 0 for padding.
    pub mask: Vec<f32>,
    /// Centre history, (T − 1, 2): frames r+1..r+T−1.
    pub y_hist: Vec<f32>,
    /// Target, (H, 2): frames r+T..r+T+H−1 (empty when cut for prediction only).
    pub target: Vec<f32>,
    /// Centre positions at frames r..r+T−1 in f64 (for baselines and metrics), (T) points.
    pub observed: Vec<Point>,
}

/// Window `r` of a cluster: T observed frames and, if `h > 0`, H target steps. `None` unless the
/// centre is present at every frame r..r+T+H−1 (and the frames exist).
pub fn cluster_window(c: &Cluster, r: usize, t: usize, h: usize) -> Option<ClusterWindow> {
    let nf = c.n_frames;
    if t < 2 || r + t + h > nf || !(r..r + t + h).all(|f| c.present[f]) {
        return None;
    }
    let n = c.n_star;
    let mut x = vec![0f32; 2 * n * t];
    let mut alpha = vec![0f32; 2 * n * t];
    let mut mask = vec![0f32; 2 * n];
    for m in 0..n {
        let real = c.is_member(m);
        mask[m] = f32::from(u8::from(real));
        mask[n + m] = mask[m];
        for i in 0..t {
            let p = c.positions[m * nf + r + i];
            x[m * t + i] = p[0] as f32;
            x[(n + m) * t + i] = p[1] as f32;
            let a = c.alpha[m * nf + r + i];
            alpha[m * t + i] = a;
            alpha[(n + m) * t + i] = a;
        }
    }
    let centre = |f: usize| c.positions[f];
    let y_hist = (r + 1..r + t)
        .flat_map(|f| centre(f).map(|v| v as f32))
        .collect();
    let target = (r + t..r + t + h)
        .flat_map(|f| centre(f).map(|v| v as f32))
        .collect();
    let observed = (r..r + t).map(centre).collect();
    Some(ClusterWindow {
        centre_id: c.centre_id,
        start: r,
        x,
        alpha,
        mask,
        y_hist,
        target,
        observed,
    })
}

/// Every kept window of a cluster, by start frame.
pub fn cluster_windows(c: &Cluster, t: usize, h: usize) -> Vec<ClusterWindow> {
    (0..c.n_frames)
        .filter_map(|r| cluster_window(c, r, t, h))
        .collect()
}

/// Train / val / test windows.
#[derive(Debug, Clone, Default)]
pub struct WindowSplits {
    /// Earliest 80 % of each cluster's windows.
    pub train: Vec<ClusterWindow>,
    /// Next 10 %.
    pub val: Vec<ClusterWindow>,
    /// Last 10 %.
    pub test: Vec<ClusterWindow>,
}

/// Chronological split per cluster (spec §8.6): of n windows (sorted by start), the first
/// ⌊0.8·n⌋ train, the next ⌊0.9·n⌋ − ⌊0.8·n⌋ val, the rest test. Clusters in the given order.
pub fn chronological_split(per_cluster: Vec<Vec<ClusterWindow>>) -> WindowSplits {
    let mut s = WindowSplits::default();
    for mut w in per_cluster {
        w.sort_by_key(|w| w.start);
        let n = w.len();
        let (a, b) = (n * 8 / 10, n * 9 / 10);
        let test = w.split_off(b);
        let val = w.split_off(a);
        s.train.extend(w);
        s.val.extend(val);
        s.test.extend(test);
    }
    s
}
