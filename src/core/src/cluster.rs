//! DA-RNN clusters on JRDB (spec §8.1, §8.5, §8.6): for each centre agent, its neighbours within a
//! radius, the scene's static key objects, padded to a fixed n*; the QTC alpha of every member and
//! frame; the DA-RNN windows cut from a cluster, and their chronological split.
//!
//! # Membership (spec §8.1, project rule)
//! * A pedestrian l ≠ k belongs to cluster(k) if at **some** frame where both are present
//!   `0 < ‖k − l‖ ≤ radius`; its whole trajectory is added.
//! * A static object belongs to cluster(k) if `‖k − o‖ ≤ radius` at some frame where k is present.
//! * Order: centre first, other pedestrians by ascending id, objects in the given order, then
//!   padding up to n*. A cluster with more than n* members is refused
//!   ([`ClusterError::TooManyMembers`]) unless the policy is [`Overflow::KeepNearest`] (serving).
//!
//! # Alpha (spec §8.5)
//! Per member j and frame f: centre 1 at every frame; padding 0 (and masked); otherwise the alpha
//! of the raw QTC state of step f−1 → f with k = centre, l = j, or 0 when there is no state (f = 0,
//! or the centre or j absent at f−1 or f). Static objects are present at every frame.
//!
//! # Windows (spec §8.6)
//! Window start r, T observed frames, H predicted steps: series X (N = 2·n*, T), x series of the
//! members first (series s = member s), then their y series (series n* + s = member s); missing
//! positions are 0. Alpha and mask are the same for a member's x and y series. The centre history
//! is the centre at frames r+1..r+T−1, the target the centre at r+T..r+T+H−1. A window is kept only
//! if the centre is present at every frame r..r+T+H−1.

use std::collections::BTreeMap;

use crate::dataset::jrdb::{JRDB_FRAME_STEP, JrdbRow};
use crate::qtc::{AlphaTable, QtcConfig, QtcError, Quantiser};
use crate::track::Point;

mod windows;

pub use windows::{
    ClusterWindow, WindowSplits, chronological_split, cluster_window, cluster_windows,
};

/// The default cluster radius, metres (spec §8.1: Hall's social distance, 3.7 m).
pub const DEFAULT_RADIUS: f64 = 3.7;

/// The default number of members per cluster n* (spec §8.1).
pub const DEFAULT_N_STAR: usize = 27;

/// Errors of cluster and window construction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClusterError {
    /// A cluster has more members than n*.
    #[error("cluster of centre {centre} has {members} members, more than n* = {n_star}")]
    TooManyMembers {
        /// Centre id.
        centre: i64,
        /// Members found (centre included).
        members: usize,
        /// The limit.
        n_star: usize,
    },
    /// A configuration value is out of its domain.
    #[error("invalid cluster configuration: {0}")]
    Config(String),
    /// Input data that cannot form tracks (duplicate rows, frames off the step grid, bad sizes).
    #[error("invalid cluster input: {0}")]
    Input(String),
    /// The QTC settings are invalid.
    #[error(transparent)]
    Qtc(#[from] QtcError),
}

/// What to do with a cluster that has more than n* members.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Overflow {
    /// Refuse it (training data: spec §8.1, "the loader fails if a cluster exceeds n*").
    #[default]
    Error,
    /// Keep the centre and the n* − 1 members that came closest to it (ties: member order),
    /// in the usual order (serving crowded snapshots).
    KeepNearest,
}

/// Cluster settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ClusterConfig {
    /// Membership radius, metres (inclusive).
    pub radius: f64,
    /// Members per cluster after padding (centre included).
    pub n_star: usize,
}

impl Default for ClusterConfig {
    fn default() -> Self {
        Self {
            radius: DEFAULT_RADIUS,
            n_star: DEFAULT_N_STAR,
        }
    }
}

impl ClusterConfig {
    /// Checks radius > 0 (finite) and n* ≥ 1.
    pub fn validate(&self) -> Result<(), ClusterError> {
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(ClusterError::Config(format!(
                "radius {} must be finite and > 0",
                self.radius
            )));
        }
        if self.n_star == 0 {
            return Err(ClusterError::Config("n* must be >= 1".into()));
        }
        Ok(())
    }
}

/// Dense tracks of a scene: agents × frames with presence.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Tracks {
    /// Agent ids, ascending (pedestrian numbers for JRDB).
    pub ids: Vec<i64>,
    /// Frames (consecutive steps of the scene).
    pub n_frames: usize,
    /// Positions, `agent * n_frames + frame`; 0 where absent.
    pub positions: Vec<Point>,
    /// Presence, `agent * n_frames + frame`.
    pub present: Vec<bool>,
}

impl Tracks {
    /// Tracks from JRDB rows: frame index = (frame − first frame) / [`JRDB_FRAME_STEP`].
    pub fn from_jrdb(rows: &[JrdbRow]) -> Result<Self, ClusterError> {
        let Some(first) = rows.iter().map(|r| r.frame).min() else {
            return Ok(Self::default());
        };
        let last = rows.iter().map(|r| r.frame).max().unwrap_or(first);
        if rows
            .iter()
            .any(|r| (r.frame - first) % JRDB_FRAME_STEP != 0)
        {
            return Err(ClusterError::Input(format!(
                "a frame is not on the {JRDB_FRAME_STEP}-frame grid starting at {first}"
            )));
        }
        let n_frames = ((last - first) / JRDB_FRAME_STEP) as usize + 1;
        let ids: Vec<i64> = rows
            .iter()
            .map(|r| r.ped)
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let index: BTreeMap<i64, usize> = ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
        let mut t = Self {
            n_frames,
            positions: vec![[0.0; 2]; ids.len() * n_frames],
            present: vec![false; ids.len() * n_frames],
            ids,
        };
        for r in rows {
            let at = index[&r.ped] * n_frames + ((r.frame - first) / JRDB_FRAME_STEP) as usize;
            if t.present[at] {
                return Err(ClusterError::Input(format!(
                    "pedestrian {} appears twice in frame {}",
                    r.ped, r.frame
                )));
            }
            t.present[at] = true;
            t.positions[at] = [r.x, r.y];
        }
        Ok(t)
    }

    /// Tracks of a snapshot where every agent is present at every frame: positions time-major
    /// (`frame * p + agent`, as a `PreparedScene`); ids are 0..p.
    pub fn from_time_major(
        positions: &[Point],
        p: usize,
        n_frames: usize,
    ) -> Result<Self, ClusterError> {
        if positions.len() != p * n_frames {
            return Err(ClusterError::Input(format!(
                "{} points for {p} agents x {n_frames} frames",
                positions.len()
            )));
        }
        let mut out = vec![[0.0; 2]; p * n_frames];
        for f in 0..n_frames {
            for a in 0..p {
                out[a * n_frames + f] = positions[f * p + a];
            }
        }
        Ok(Self {
            ids: (0..p as i64).collect(),
            n_frames,
            positions: out,
            present: vec![true; p * n_frames],
        })
    }

    /// Number of agents.
    pub fn num_agents(&self) -> usize {
        self.ids.len()
    }

    fn at(&self, agent: usize, frame: usize) -> Option<Point> {
        let i = agent * self.n_frames + frame;
        self.present[i].then(|| self.positions[i])
    }

    fn check(&self) -> Result<(), ClusterError> {
        let n = self.ids.len() * self.n_frames;
        if self.positions.len() != n || self.present.len() != n {
            return Err(ClusterError::Input(
                "track buffers do not match ids x frames".into(),
            ));
        }
        if self.ids.windows(2).any(|w| w[0] >= w[1]) {
            return Err(ClusterError::Input(
                "track ids must be strictly ascending".into(),
            ));
        }
        Ok(())
    }
}

/// What a cluster member is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Member {
    /// The centre agent (agent index in the tracks).
    Centre(usize),
    /// Another agent (agent index in the tracks).
    Agent(usize),
    /// A static object (index in the object list).
    Object(usize),
}

/// One cluster over all frames of its tracks.
#[derive(Debug, Clone, PartialEq)]
pub struct Cluster {
    /// Id of the centre.
    pub centre_id: i64,
    /// Real members (≤ n*), centre first; members `members.len()..n_star` are padding.
    pub members: Vec<Member>,
    /// n*.
    pub n_star: usize,
    /// Frames.
    pub n_frames: usize,
    /// Positions, `member * n_frames + frame`, n* members; 0 where absent and for padding.
    pub positions: Vec<Point>,
    /// Presence, same layout; padding is never present.
    pub present: Vec<bool>,
    /// Alpha, same layout (see the module docs).
    pub alpha: Vec<f32>,
}

impl Cluster {
    /// Whether member slot `m` is a real member (unmasked).
    pub fn is_member(&self, m: usize) -> bool {
        m < self.members.len()
    }

    /// Alpha of member slot `m` at `frame`.
    pub fn alpha_at(&self, m: usize, frame: usize) -> f32 {
        self.alpha[m * self.n_frames + frame]
    }
}

/// Builds clusters of tracks; holds the QTC quantiser and alpha table.
#[derive(Debug, Clone)]
pub struct ClusterBuilder {
    cfg: ClusterConfig,
    quantiser: Quantiser,
    alpha: AlphaTable,
}

fn dist(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

impl ClusterBuilder {
    /// A builder for the given cluster and QTC settings (both validated).
    pub fn new(cfg: ClusterConfig, qtc: &QtcConfig) -> Result<Self, ClusterError> {
        cfg.validate()?;
        let quantiser = Quantiser::new(qtc)?;
        let alpha = AlphaTable::new(qtc.calculus, qtc.cnd_rule);
        Ok(Self {
            cfg,
            quantiser,
            alpha,
        })
    }

    /// The cluster settings.
    pub fn config(&self) -> ClusterConfig {
        self.cfg
    }

    /// The cluster of agent index `centre`, with `objects` as constant agents.
    pub fn build(
        &self,
        tracks: &Tracks,
        objects: &[Point],
        centre: usize,
        overflow: Overflow,
    ) -> Result<Cluster, ClusterError> {
        tracks.check()?;
        if centre >= tracks.num_agents() {
            return Err(ClusterError::Input(format!(
                "centre index {centre} out of {} agents",
                tracks.num_agents()
            )));
        }
        if objects.iter().flatten().any(|v| !v.is_finite()) {
            return Err(ClusterError::Input("non-finite static object".into()));
        }
        let (r, nf) = (self.cfg.radius, tracks.n_frames);
        // Candidates with their closest approach to the centre.
        let mut cands: Vec<(Member, f64)> = Vec::new();
        for l in (0..tracks.num_agents()).filter(|&l| l != centre) {
            let mut best = f64::INFINITY;
            for f in 0..nf {
                if let (Some(k), Some(p)) = (tracks.at(centre, f), tracks.at(l, f)) {
                    let d = dist(k, p);
                    if d > 0.0 && d <= r {
                        best = best.min(d);
                    }
                }
            }
            if best.is_finite() {
                cands.push((Member::Agent(l), best));
            }
        }
        for (o, &q) in objects.iter().enumerate() {
            let best = (0..nf)
                .filter_map(|f| tracks.at(centre, f))
                .map(|k| dist(k, q))
                .filter(|&d| d <= r)
                .fold(f64::INFINITY, f64::min);
            if best.is_finite() {
                cands.push((Member::Object(o), best));
            }
        }
        let n_star = self.cfg.n_star;
        if cands.len() + 1 > n_star {
            match overflow {
                Overflow::Error => {
                    return Err(ClusterError::TooManyMembers {
                        centre: tracks.ids[centre],
                        members: cands.len() + 1,
                        n_star,
                    });
                }
                Overflow::KeepNearest => {
                    let mut by_distance: Vec<usize> = (0..cands.len()).collect();
                    by_distance.sort_by(|&a, &b| cands[a].1.total_cmp(&cands[b].1).then(a.cmp(&b)));
                    let mut keep = vec![false; cands.len()];
                    for &i in by_distance.iter().take(n_star - 1) {
                        keep[i] = true;
                    }
                    let mut k = keep.into_iter();
                    cands.retain(|_| k.next().unwrap_or(false));
                }
            }
        }
        let mut members = vec![Member::Centre(centre)];
        members.extend(cands.iter().map(|c| c.0));

        let mut positions = vec![[0.0; 2]; n_star * nf];
        let mut present = vec![false; n_star * nf];
        let mut alpha = vec![0f32; n_star * nf];
        for (m, member) in members.iter().enumerate() {
            for f in 0..nf {
                let p = match *member {
                    Member::Centre(a) | Member::Agent(a) => tracks.at(a, f),
                    Member::Object(o) => Some(objects[o]),
                };
                if let Some(p) = p {
                    positions[m * nf + f] = p;
                    present[m * nf + f] = true;
                }
            }
        }
        for m in 0..members.len() {
            for f in 0..nf {
                alpha[m * nf + f] = if m == 0 {
                    1.0
                } else if f == 0 || !(present[f - 1] && present[f]) {
                    // present[f] is the centre's presence (member 0).
                    0.0
                } else if !(present[m * nf + f - 1] && present[m * nf + f]) {
                    0.0
                } else {
                    let (idx, _) = self.quantiser.index(
                        positions[f - 1],
                        positions[f],
                        positions[m * nf + f - 1],
                        positions[m * nf + f],
                    );
                    self.alpha.get(idx).unwrap_or(0.0)
                };
            }
        }
        Ok(Cluster {
            centre_id: tracks.ids[centre],
            members,
            n_star,
            n_frames: nf,
            positions,
            present,
            alpha,
        })
    }

    /// Clusters of every agent as centre, in id order ([`Overflow::Error`]).
    pub fn build_all(
        &self,
        tracks: &Tracks,
        objects: &[Point],
    ) -> Result<Vec<Cluster>, ClusterError> {
        (0..tracks.num_agents())
            .map(|c| self.build(tracks, objects, c, Overflow::Error))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{CAFE_OBJECTS, JRDB_CAFE_FILE, read_jrdb, test_data_root};
    use crate::qtc::Cnd;

    type R = Result<(), Box<dyn std::error::Error>>;

    fn tracks(agents: &[(i64, Vec<Option<Point>>)]) -> Tracks {
        let nf = agents[0].1.len();
        let mut t = Tracks {
            ids: agents.iter().map(|a| a.0).collect(),
            n_frames: nf,
            positions: vec![[0.0; 2]; agents.len() * nf],
            present: vec![false; agents.len() * nf],
        };
        for (a, (_, track)) in agents.iter().enumerate() {
            for (f, p) in track.iter().enumerate() {
                if let Some(p) = p {
                    t.positions[a * nf + f] = *p;
                    t.present[a * nf + f] = true;
                }
            }
        }
        t
    }

    fn builder(radius: f64, n_star: usize) -> ClusterBuilder {
        ClusterBuilder::new(ClusterConfig { radius, n_star }, &QtcConfig::default())
            .expect("valid config")
    }

    #[test]
    fn radius_is_inclusive_and_zero_distance_excluded() -> R {
        // Centre at the origin; agent 5 exactly at the radius at frame 1; agent 7 just outside
        // always; agent 9 at distance 0 (same point) only.
        let t = tracks(&[
            (1, vec![Some([0.0, 0.0]), Some([0.0, 0.0])]),
            (5, vec![Some([10.0, 0.0]), Some([3.0, 4.0])]),
            (7, vec![Some([5.0 + 1e-9, 0.0]), Some([0.0, 5.0 + 1e-9])]),
            (9, vec![Some([0.0, 0.0]), None]),
        ]);
        let c = builder(5.0, 6).build(&t, &[], 0, Overflow::Error)?;
        assert_eq!(c.members, vec![Member::Centre(0), Member::Agent(1)]);
        // Membership needs both present at the same frame.
        let t = tracks(&[
            (1, vec![Some([0.0, 0.0]), None]),
            (2, vec![None, Some([1.0, 0.0])]),
        ]);
        let c = builder(5.0, 4).build(&t, &[], 0, Overflow::Error)?;
        assert_eq!(c.members, vec![Member::Centre(0)]);
        Ok(())
    }

    #[test]
    fn order_padding_objects_and_alpha() -> R {
        // Centre id 4 is not the smallest: it still comes first; others by ascending id.
        let t = tracks(&[
            (
                2,
                vec![Some([1.0, 0.0]), Some([1.0, 0.0]), Some([1.0, 0.0])],
            ),
            (
                4,
                vec![Some([0.0, 0.0]), Some([0.5, 0.0]), Some([1.0, 1.0])],
            ),
            (6, vec![None, Some([0.0, 1.0]), Some([0.0, 1.5])]),
        ]);
        let objects = [[50.0, 50.0], [0.0, 2.0]];
        let b = builder(3.0, 6);
        let c = b.build(&t, &objects, 1, Overflow::Error)?;
        assert_eq!(
            c.members,
            vec![
                Member::Centre(1),
                Member::Agent(0),
                Member::Agent(2),
                Member::Object(1)
            ]
        );
        assert_eq!(c.centre_id, 4);
        assert!(c.is_member(3) && !c.is_member(4));
        let nf = 3;
        // Padding: zero positions, absent, alpha 0.
        for m in 4..6 {
            for f in 0..nf {
                assert_eq!(c.positions[m * nf + f], [0.0, 0.0]);
                assert!(!c.present[m * nf + f]);
                assert_eq!(c.alpha_at(m, f), 0.0);
            }
        }
        // Centre: 1 everywhere. Frame 0: 0 for others. Agent 6 missing at frame 0: 0 at frame 1.
        for f in 0..nf {
            assert_eq!(c.alpha_at(0, f), 1.0);
        }
        assert_eq!(c.alpha_at(1, 0), 0.0);
        assert_eq!(c.alpha_at(2, 1), 0.0);
        assert!(c.alpha_at(2, 2) > 0.0);
        // The object is constant and present; its alpha is that of the QTC state with its own
        // symbols 0 (alpha of the state from the quantiser and the CND).
        assert!(c.present[3 * nf] && c.positions[3 * nf + 2] == [0.0, 2.0]);
        let q = Quantiser::new(&QtcConfig::default())?;
        let cnd = Cnd::new(QtcConfig::default().calculus, QtcConfig::default().cnd_rule);
        let (idx, _) = q.index([0.5, 0.0], [1.0, 1.0], [0.0, 2.0], [0.0, 2.0]);
        assert_eq!(c.alpha_at(3, 2), cnd.alpha(idx) as f32);
        let state = QtcConfig::default().calculus.state(idx).ok_or("state")?;
        assert_eq!(state.symbols()[1], crate::qtc::Symbol::Zero);
        assert_eq!(state.symbols()[3], crate::qtc::Symbol::Zero);
        // An object beyond the radius is never a member; one within it only while the centre is
        // present.
        let t2 = tracks(&[
            (1, vec![None, Some([0.0, 0.0])]),
            (2, vec![Some([9.0, 9.0]), None]),
        ]);
        let c2 = b.build(&t2, &[[9.0, 9.0], [3.0, 0.0]], 0, Overflow::Error)?;
        assert_eq!(c2.members, vec![Member::Centre(0), Member::Object(1)]);
        Ok(())
    }

    #[test]
    fn overflow_is_refused_or_truncated_to_the_nearest() -> R {
        let t = tracks(&[
            (1, vec![Some([0.0, 0.0])]),
            (2, vec![Some([2.0, 0.0])]),
            (3, vec![Some([1.0, 0.0])]),
            (4, vec![Some([3.0, 0.0])]),
        ]);
        let b = builder(3.7, 3);
        let e = b.build(&t, &[], 0, Overflow::Error).expect_err("too many");
        assert_eq!(
            e,
            ClusterError::TooManyMembers {
                centre: 1,
                members: 4,
                n_star: 3
            }
        );
        let c = b.build(&t, &[], 0, Overflow::KeepNearest)?;
        assert_eq!(
            c.members,
            vec![Member::Centre(0), Member::Agent(1), Member::Agent(2)]
        );
        assert!(builder(3.7, 27).build(&t, &[], 7, Overflow::Error).is_err());
        assert!(
            ClusterBuilder::new(
                ClusterConfig {
                    radius: 0.0,
                    n_star: 3
                },
                &QtcConfig::default()
            )
            .is_err()
        );
        assert!(
            ClusterBuilder::new(
                ClusterConfig {
                    radius: 1.0,
                    n_star: 0
                },
                &QtcConfig::default()
            )
            .is_err()
        );
        Ok(())
    }

    #[test]
    fn windows_layout_and_presence_rule() -> R {
        let t = tracks(&[
            (1, (0..6).map(|f| Some([f as f64, 0.0])).collect()),
            (
                2,
                vec![
                    Some([0.0, 1.0]),
                    Some([0.0, 1.0]),
                    None,
                    Some([0.0, 1.0]),
                    Some([0.0, 1.0]),
                    Some([0.0, 1.0]),
                ],
            ),
        ]);
        let c = builder(3.7, 3).build(&t, &[], 0, Overflow::Error)?;
        let ws = cluster_windows(&c, 3, 2);
        assert_eq!(ws.iter().map(|w| w.start).collect::<Vec<_>>(), vec![0, 1]);
        let w = &ws[1];
        // x series of member 0 (centre), x of member 1, padding, then the y series.
        assert_eq!(&w.x[0..3], &[1.0, 2.0, 3.0]);
        assert_eq!(&w.x[3..6], &[0.0, 0.0, 0.0]);
        assert_eq!(&w.x[3 * 3 + 3..3 * 3 + 6], &[1.0, 0.0, 1.0]); // y of member 1, missing at frame 2
        assert_eq!(w.mask, vec![1.0, 1.0, 0.0, 1.0, 1.0, 0.0]);
        assert_eq!(&w.alpha[3..6], &w.alpha[12..15]);
        assert_eq!(w.alpha[3 + 1], 0.0); // member 1 absent at frame 2
        assert_eq!(w.y_hist, vec![2.0, 0.0, 3.0, 0.0]);
        assert_eq!(w.target, vec![4.0, 0.0, 5.0, 0.0]);
        // A centre gap removes every window that spans it.
        let mut t2 = t.clone();
        t2.present[3] = false;
        let c2 = builder(3.7, 3).build(&t2, &[], 0, Overflow::Error)?;
        assert!(cluster_windows(&c2, 3, 2).is_empty());
        let split = chronological_split(vec![
            (0..20)
                .filter_map(|_| ws.first().cloned())
                .enumerate()
                .map(|(i, mut w)| {
                    w.start = 19 - i;
                    w
                })
                .collect(),
        ]);
        assert_eq!(
            (split.train.len(), split.val.len(), split.test.len()),
            (16, 2, 2)
        );
        assert!(
            split.train.iter().all(|w| w.start < 16) && split.test.iter().all(|w| w.start >= 18)
        );
        Ok(())
    }

    #[test]
    fn staged_cafe_clusters_match_the_spec_counts() -> R {
        let rows = read_jrdb(&test_data_root().join(JRDB_CAFE_FILE))?;
        let t = Tracks::from_jrdb(&rows)?;
        assert_eq!((t.num_agents(), t.n_frames), (37, 288));
        let objects: Vec<Point> = CAFE_OBJECTS.iter().map(|o| [o.x, o.y]).collect();
        let clusters = builder(DEFAULT_RADIUS, DEFAULT_N_STAR).build_all(&t, &objects)?;
        let largest = clusters
            .iter()
            .max_by_key(|c| c.members.len())
            .ok_or("none")?;
        assert_eq!((largest.centre_id, largest.members.len()), (27, 26));
        let n_obj = largest
            .members
            .iter()
            .filter(|m| matches!(m, Member::Object(_)))
            .count();
        assert_eq!(n_obj, 3);
        // Spec §8.6: 6,116 windows from 33 centres (H = 8), 5,949 from 32 (H = 13).
        for (h, windows, centres) in [(8, 6116, 33), (13, 5949, 32)] {
            let per: Vec<Vec<ClusterWindow>> =
                clusters.iter().map(|c| cluster_windows(c, 5, h)).collect();
            assert_eq!(per.iter().map(Vec::len).sum::<usize>(), windows, "H = {h}");
            assert_eq!(
                per.iter().filter(|w| !w.is_empty()).count(),
                centres,
                "H = {h}"
            );
        }
        // Alpha: centre 1; every other member at most 1/9 (N(s) >= 9 for QTC_C); objects only
        // 0 (no state), 1/11, 1/27 or 1/80, since their own symbols are always `0` (spec §4).
        for c in &clusters {
            for (m, member) in c.members.iter().enumerate() {
                for f in 0..c.n_frames {
                    let a = c.alpha_at(m, f);
                    match member {
                        Member::Centre(_) => assert_eq!(a, 1.0),
                        Member::Agent(_) => assert!(a <= 1.0 / 9.0 + 1e-7, "{a}"),
                        Member::Object(_) => assert!(
                            [0.0, 1.0 / 11.0, 1.0 / 27.0, 1.0 / 80.0]
                                .iter()
                                .any(|v| (a - v).abs() < 1e-7),
                            "object alpha {a}"
                        ),
                    }
                }
            }
        }
        // Tighter n* is refused on the real data.
        let e = builder(DEFAULT_RADIUS, 25)
            .build_all(&t, &objects)
            .expect_err("overflow");
        assert!(matches!(e, ClusterError::TooManyMembers { .. }));
        Ok(())
    }
}
