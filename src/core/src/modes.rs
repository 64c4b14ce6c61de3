//! Per-person modes: a few paths with a confidence each, reduced from many joint draws.
//!
//! A model draws M joint samples of a scene; a planner wants, per person, K paths and how likely
//! each is (Autoware's `PredictedPath.confidence`). [`agent_modes`] clusters one person's M drawn
//! paths into at most K clusters and returns one path per cluster with confidence = the
//! cluster's share of the draws (the confidences of a person sum to 1). Deterministic: the same
//! draws give the same modes (no random initialisation).
//!
//! - [`ClusterRule::FarthestPoint`]: the first centre is the draw nearest the mean of all draws;
//!   each next centre is the draw farthest from the centres chosen so far (until K, or until
//!   every draw coincides with a centre); every draw joins its nearest centre.
//! - [`ClusterRule::KMeans`]: the farthest-point centres, then Lloyd's iterations (assign to the
//!   nearest centre, move each centre to its members' mean) until no draw changes cluster, at most
//!   [`KMEANS_ITERATIONS`] times.
//! - [`ClusterRule::MinRisk`]: centres picked greedily among the draws to minimise the expected
//!   brier-minFDE of the modes were the truth one of the draws (the private module `risk`); once
//!   no draw lowers that risk, those that raise it least fill K.
//!
//! Distances are on the whole path (the mean of the per-step squared distances) or on the
//! endpoint only ([`ClusterSpace`]). A mode's path is its cluster's mean path or the member
//! nearest that mean ([`Representative`]). Modes are ordered by confidence, highest first (ties:
//! the earlier centre first).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::track::Point;
use crate::{Error, Result};

mod risk;

/// Lloyd's iterations at most ([`ClusterRule::KMeans`]).
pub const KMEANS_ITERATIONS: usize = 20;

/// How draws are grouped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum ClusterRule {
    /// Farthest-point centres (draws themselves), nearest-centre assignment.
    FarthestPoint,
    /// Farthest-point initialisation, then k-means (Lloyd) iterations.
    KMeans,
    /// Greedy centres (draws) that minimise the draws' expected brier-minFDE.
    MinRisk,
}

/// What the distance between two draws looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum ClusterSpace {
    /// Every step of the path.
    Path,
    /// The final point only.
    Endpoint,
}

/// Which path stands for a cluster.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Representative {
    /// The members' mean path.
    Mean,
    /// The member nearest the members' mean path (a path the model drew).
    Medoid,
}

/// The reduction of M draws to K modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModeConfig {
    /// Modes per person at most (K).
    pub k: usize,
    /// How draws are grouped.
    pub rule: ClusterRule,
    /// What distances look at.
    pub space: ClusterSpace,
    /// Which path stands for a cluster.
    pub representative: Representative,
}

impl Default for ModeConfig {
    /// K = 6, farthest-point on the endpoints, the cluster mean: the settings chosen on val
    /// (docs/results.md, "Modes: the settings chosen on val").
    fn default() -> Self {
        Self {
            k: 6,
            rule: ClusterRule::FarthestPoint,
            space: ClusterSpace::Endpoint,
            representative: Representative::Mean,
        }
    }
}

/// One mode of one person.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// The path, one point per predicted step.
    pub path: Vec<Point>,
    /// The share of the draws in this mode's cluster, in (0, 1].
    pub confidence: f64,
}

/// The modes of one person from `draws` (M paths of `steps` points each, draw-major:
/// `draws[m * steps + t]`): at most `cfg.k`, fewer when fewer draws are distinct.
pub fn agent_modes(draws: &[Point], steps: usize, cfg: &ModeConfig) -> Result<Vec<Mode>> {
    if cfg.k == 0 || steps == 0 || draws.is_empty() || !draws.len().is_multiple_of(steps) {
        return Err(Error::InvalidArgument(format!(
            "modes need K ≥ 1 and whole paths (K {}, {} points of {steps}-step paths)",
            cfg.k,
            draws.len()
        )));
    }
    let paths: Vec<&[Point]> = draws.chunks(steps).collect();
    let features: Vec<Vec<f64>> = paths.iter().map(|p| feature(p, cfg.space)).collect();
    let mut centres = match cfg.rule {
        ClusterRule::MinRisk => risk::min_risk_centres(&features, cfg.k),
        _ => farthest_point_centres(&features, cfg.k),
    };
    let mut assign = assign_nearest(&features, &centres);
    if cfg.rule == ClusterRule::KMeans {
        for _ in 0..KMEANS_ITERATIONS {
            centres = cluster_means(&features, &assign, centres.len());
            let next = assign_nearest(&features, &centres);
            if next == assign {
                break;
            }
            assign = next;
        }
    }
    Ok(modes_of(&paths, &assign, centres.len(), cfg.representative))
}

/// The modes of every agent of a window's `samples` (M joint draws, sample-major then
/// time-major: `(m * steps + t) * agents + agent`), agent by agent.
pub fn scene_modes(
    samples: &[Point],
    steps: usize,
    agents: usize,
    cfg: &ModeConfig,
) -> Result<Vec<Vec<Mode>>> {
    let per_draw = steps * agents;
    if per_draw == 0 || !samples.len().is_multiple_of(per_draw) {
        return Err(Error::InvalidArgument(format!(
            "{} points are not whole draws of {agents} agents × {steps} steps",
            samples.len()
        )));
    }
    let m = samples.len() / per_draw;
    (0..agents)
        .map(|a| {
            let draws: Vec<Point> = (0..m)
                .flat_map(|d| (0..steps).map(move |t| (d * steps + t) * agents + a))
                .map(|i| samples[i])
                .collect();
            agent_modes(&draws, steps, cfg)
        })
        .collect()
}

/// The modes of clusters `assign` (draw → cluster), highest confidence first; empty clusters
/// are left out.
fn modes_of(
    paths: &[&[Point]],
    assign: &[usize],
    clusters: usize,
    representative: Representative,
) -> Vec<Mode> {
    let m = paths.len() as f64;
    let mut modes: Vec<(usize, Mode)> = (0..clusters)
        .filter_map(|c| {
            let members: Vec<&[Point]> = assign
                .iter()
                .zip(paths)
                .filter(|(a, _)| **a == c)
                .map(|(_, p)| *p)
                .collect();
            (!members.is_empty()).then(|| {
                let mode = Mode {
                    path: represent(&members, representative),
                    confidence: members.len() as f64 / m,
                };
                (c, mode)
            })
        })
        .collect();
    modes.sort_by(|(ca, a), (cb, b)| b.confidence.total_cmp(&a.confidence).then(ca.cmp(cb)));
    modes.into_iter().map(|(_, mode)| mode).collect()
}

/// The path standing for `members`.
fn represent(members: &[&[Point]], representative: Representative) -> Vec<Point> {
    let mean = mean_path(members);
    match representative {
        Representative::Mean => mean,
        Representative::Medoid => {
            let target = feature(&mean, ClusterSpace::Path);
            members
                .iter()
                .min_by(|a, b| {
                    let da = sq_dist(&feature(a, ClusterSpace::Path), &target);
                    let db = sq_dist(&feature(b, ClusterSpace::Path), &target);
                    da.total_cmp(&db)
                })
                .map_or(mean.clone(), |p| p.to_vec())
        }
    }
}

/// The pointwise mean of equally long paths.
fn mean_path(members: &[&[Point]]) -> Vec<Point> {
    let n = members.len().max(1) as f64;
    let steps = members.first().map_or(0, |p| p.len());
    (0..steps)
        .map(|t| {
            let (x, y) = members
                .iter()
                .fold((0.0, 0.0), |(x, y), p| (x + p[t][0], y + p[t][1]));
            [x / n, y / n]
        })
        .collect()
}

/// The clustering coordinates of one path: all its points, or its last one.
fn feature(path: &[Point], space: ClusterSpace) -> Vec<f64> {
    let points = match space {
        ClusterSpace::Path => path,
        ClusterSpace::Endpoint => &path[path.len().saturating_sub(1)..],
    };
    points.iter().flat_map(|p| [p[0], p[1]]).collect()
}

pub(crate) fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Up to `k` centres: the draw nearest the mean, then repeatedly the draw farthest from the
/// chosen ones (stopping early when every draw coincides with a centre).
fn farthest_point_centres(features: &[Vec<f64>], k: usize) -> Vec<Vec<f64>> {
    let dims = features[0].len();
    let n = features.len() as f64;
    let mean: Vec<f64> = (0..dims)
        .map(|d| features.iter().map(|f| f[d]).sum::<f64>() / n)
        .collect();
    let first = argmin(features.iter().map(|f| sq_dist(f, &mean)));
    let mut centres = vec![features[first].clone()];
    let mut nearest: Vec<f64> = features.iter().map(|f| sq_dist(f, &centres[0])).collect();
    while centres.len() < k {
        let far = argmax(nearest.iter().copied());
        if nearest[far] <= 0.0 {
            break;
        }
        let centre = features[far].clone();
        for (d, f) in nearest.iter_mut().zip(features) {
            *d = d.min(sq_dist(f, &centre));
        }
        centres.push(centre);
    }
    centres
}

/// Each feature's nearest centre (the first of equals).
fn assign_nearest(features: &[Vec<f64>], centres: &[Vec<f64>]) -> Vec<usize> {
    features
        .iter()
        .map(|f| argmin(centres.iter().map(|c| sq_dist(f, c))))
        .collect()
}

/// The mean of each cluster's members; an empty cluster keeps no members and gets an infinite
/// centre (nothing is assigned to it again).
fn cluster_means(features: &[Vec<f64>], assign: &[usize], clusters: usize) -> Vec<Vec<f64>> {
    let dims = features[0].len();
    let mut sums = vec![vec![0.0; dims]; clusters];
    let mut counts = vec![0usize; clusters];
    for (f, &c) in features.iter().zip(assign) {
        counts[c] += 1;
        for (s, v) in sums[c].iter_mut().zip(f) {
            *s += v;
        }
    }
    sums.into_iter()
        .zip(counts)
        .map(|(s, n)| match n {
            0 => vec![f64::INFINITY; dims],
            n => s.into_iter().map(|v| v / n as f64).collect(),
        })
        .collect()
}

fn argmin(values: impl Iterator<Item = f64>) -> usize {
    values
        .enumerate()
        .fold(
            (0, f64::INFINITY),
            |best, (i, v)| {
                if v < best.1 { (i, v) } else { best }
            },
        )
        .0
}

fn argmax(values: impl Iterator<Item = f64>) -> usize {
    values
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |best, (i, v)| {
            if v > best.1 { (i, v) } else { best }
        })
        .0
}

macro_rules! text_enum {
    ($ty:ty, $what:literal, $($variant:path => $name:literal),+) => {
        impl fmt::Display for $ty {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(match self { $($variant => $name),+ })
            }
        }
        impl FromStr for $ty {
            type Err = Error;
            fn from_str(s: &str) -> Result<Self> {
                match s {
                    $($name => Ok($variant),)+
                    _ => Err(Error::InvalidArgument(format!(
                        concat!("unknown ", $what, " {:?} (", $($name, " "),+, ")"), s
                    ))),
                }
            }
        }
    };
}

text_enum!(ClusterRule, "cluster rule", ClusterRule::FarthestPoint => "farthest-point", ClusterRule::KMeans => "k-means", ClusterRule::MinRisk => "min-risk");
text_enum!(ClusterSpace, "cluster space", ClusterSpace::Path => "path", ClusterSpace::Endpoint => "endpoint");
text_enum!(Representative, "representative", Representative::Mean => "mean", Representative::Medoid => "medoid");

#[cfg(test)]
mod tests {
    use super::*;

    /// `m` straight 3-step paths: `share` of them heading +x, the rest +y, each offset by a
    /// small per-draw jitter.
    fn two_groups(m: usize, share: usize) -> Vec<Point> {
        (0..m)
            .flat_map(|i| {
                let j = i as f64 * 1e-3;
                (1..=3).map(move |t| {
                    let t = t as f64;
                    if i < share { [t, j] } else { [j, t] }
                })
            })
            .collect()
    }

    fn cfg(k: usize, rule: ClusterRule) -> ModeConfig {
        ModeConfig {
            k,
            rule,
            space: ClusterSpace::Path,
            representative: Representative::Mean,
        }
    }

    #[test]
    fn two_groups_give_two_modes_with_their_shares() -> Result<()> {
        for rule in [
            ClusterRule::FarthestPoint,
            ClusterRule::KMeans,
            ClusterRule::MinRisk,
        ] {
            let modes = agent_modes(&two_groups(20, 15), 3, &cfg(2, rule))?;
            assert_eq!(modes.len(), 2, "{rule}");
            assert!((modes[0].confidence - 0.75).abs() < 1e-12, "{rule}");
            assert!((modes[1].confidence - 0.25).abs() < 1e-12, "{rule}");
            assert!(modes[0].path[2][0] > 2.9, "the larger group heads +x");
            assert!(modes[1].path[2][1] > 2.9, "the smaller group heads +y");
        }
        Ok(())
    }

    #[test]
    fn confidences_sum_to_one_and_identical_draws_give_one_mode() -> Result<()> {
        let modes = agent_modes(&two_groups(40, 13), 3, &cfg(6, ClusterRule::KMeans))?;
        assert!(modes.len() <= 6);
        let sum: f64 = modes.iter().map(|m| m.confidence).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        assert!(modes.windows(2).all(|w| w[0].confidence >= w[1].confidence));
        let same: Vec<Point> = (0..10).flat_map(|_| [[1.0, 2.0], [2.0, 3.0]]).collect();
        let one = agent_modes(&same, 2, &cfg(6, ClusterRule::FarthestPoint))?;
        assert_eq!(one.len(), 1);
        assert_eq!(one[0].confidence, 1.0);
        assert_eq!(one[0].path, vec![[1.0, 2.0], [2.0, 3.0]]);
        Ok(())
    }

    #[test]
    fn the_medoid_is_a_drawn_path_and_the_mean_is_the_average() -> Result<()> {
        let draws = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [3.0, 0.0]];
        let one = |representative| ModeConfig {
            k: 1,
            rule: ClusterRule::KMeans,
            space: ClusterSpace::Path,
            representative,
        };
        let mean = agent_modes(&draws, 2, &one(Representative::Mean))?;
        assert_eq!(mean[0].path, vec![[0.0, 0.0], [2.0, 0.0]]);
        let medoid = agent_modes(&draws, 2, &one(Representative::Medoid))?;
        assert_eq!(
            medoid[0].path,
            vec![[0.0, 0.0], [1.0, 0.0]],
            "the first nearest"
        );
        Ok(())
    }

    #[test]
    fn endpoint_clustering_ignores_the_way_there() -> Result<()> {
        // Two draws that end together by different ways, one that ends elsewhere.
        let draws = vec![
            [0.0, 5.0],
            [1.0, 1.0],
            [0.0, -5.0],
            [1.0, 1.0],
            [0.0, 0.0],
            [9.0, 9.0],
        ];
        let by = |space| ModeConfig {
            k: 2,
            rule: ClusterRule::FarthestPoint,
            space,
            representative: Representative::Mean,
        };
        let end = agent_modes(&draws, 2, &by(ClusterSpace::Endpoint))?;
        assert!((end[0].confidence - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(end[0].path[1], [1.0, 1.0]);
        Ok(())
    }

    #[test]
    fn bad_arguments_are_refused() {
        let draws = two_groups(4, 2);
        assert!(agent_modes(&draws, 3, &cfg(0, ClusterRule::KMeans)).is_err());
        assert!(agent_modes(&draws, 5, &cfg(2, ClusterRule::KMeans)).is_err());
        assert!(agent_modes(&[], 3, &cfg(2, ClusterRule::KMeans)).is_err());
        for s in ["farthest-point", "k-means", "min-risk"] {
            assert_eq!(
                s.parse::<ClusterRule>().map(|r| r.to_string()).ok(),
                Some(s.into())
            );
        }
        assert!("kmeans".parse::<ClusterRule>().is_err());
    }
}
