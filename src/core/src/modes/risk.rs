//! The centres of [`super::ClusterRule::MinRisk`].
//!
//! Take the M draws as equally likely futures. For a set of centres (draws), every draw joins
//! its nearest centre, and cluster k, holding a share q_k of the draws, gets confidence q_k. Were
//! the truth draw m, brier-minFDE would score the modes as the distance from m to its nearest
//! centre plus (1 − q_k)², k that centre's cluster. The centres minimise the expected score over
//! the draws,
//!
//! ```text
//! R = (1/M) Σ_m min_c d(m, c) + Σ_k q_k (1 − q_k)²
//! ```
//!
//! greedily: the first is the draw of least mean distance to all (R's second term is then 0),
//! each next one the draw that lowers R most (or, once none lowers it, raises it least), until K
//! centres or until every draw coincides with a centre. d is the Euclidean distance of the
//! features: on the endpoint the FDE, on whole paths the root mean square over the steps. The
//! cost is O(K·M²) per person, on an M × M distance table.

use super::sq_dist;

/// Up to `k` centres chosen to minimise the draws' expected brier-minFDE (module docs).
pub(super) fn min_risk_centres(features: &[Vec<f64>], k: usize) -> Vec<Vec<f64>> {
    let table = DistanceTable::new(features);
    let first = (0..table.m)
        .min_by(|&a, &b| table.total(a).total_cmp(&table.total(b)))
        .unwrap_or(0);
    let mut state = Assignment::new(&table, first);
    let mut centres = vec![first];
    let mut moved = Vec::with_capacity(k);
    while centres.len() < k {
        let best = (0..table.m)
            .filter(|&c| state.nearest[c] > 0.0)
            .map(|c| (c, state.risk_with(&table, c, &mut moved)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((c, _)) = best else { break };
        state.add(&table, c);
        centres.push(c);
    }
    centres.into_iter().map(|c| features[c].clone()).collect()
}

/// Pairwise distances of the draws, row-major.
struct DistanceTable {
    m: usize,
    d: Vec<f64>,
}

impl DistanceTable {
    fn new(features: &[Vec<f64>]) -> Self {
        let m = features.len();
        let steps = (features[0].len() / 2).max(1) as f64;
        let mut d = vec![0.0; m * m];
        for a in 0..m {
            for b in a + 1..m {
                let v = (sq_dist(&features[a], &features[b]) / steps).sqrt();
                d[a * m + b] = v;
                d[b * m + a] = v;
            }
        }
        Self { m, d }
    }

    fn row(&self, c: usize) -> &[f64] {
        &self.d[c * self.m..(c + 1) * self.m]
    }

    /// The summed distance of draw `c` to all draws.
    fn total(&self, c: usize) -> f64 {
        self.row(c).iter().sum()
    }
}

/// Each draw's nearest centre so far, its distance, and the clusters' sizes.
struct Assignment {
    nearest: Vec<f64>,
    owner: Vec<usize>,
    counts: Vec<usize>,
}

impl Assignment {
    fn new(table: &DistanceTable, first: usize) -> Self {
        Self {
            nearest: table.row(first).to_vec(),
            owner: vec![0; table.m],
            counts: vec![table.m],
        }
    }

    #[cfg(test)]
    fn risk(&self) -> f64 {
        let m = self.nearest.len() as f64;
        self.nearest.iter().sum::<f64>() / m + penalty(self.counts.iter().copied(), m)
    }

    /// R with `c` added as a centre (a draw moves to it only when strictly nearer); `moved` is
    /// scratch space (how many draws each cluster would lose), branch-free in the loop.
    fn risk_with(&self, table: &DistanceTable, c: usize, moved: &mut Vec<usize>) -> f64 {
        moved.clear();
        moved.resize(self.counts.len(), 0);
        let mut sum = 0.0;
        for ((&d, &near), &owner) in table.row(c).iter().zip(&self.nearest).zip(&self.owner) {
            moved[owner] += usize::from(d < near);
            sum += d.min(near);
        }
        let m = self.nearest.len() as f64;
        let joined: usize = moved.iter().sum();
        let sizes = self.counts.iter().zip(moved.iter()).map(|(n, out)| n - out);
        sum / m + penalty(sizes.chain([joined]), m)
    }

    fn add(&mut self, table: &DistanceTable, c: usize) {
        let cluster = self.counts.len();
        self.counts.push(0);
        for (i, &d) in table.row(c).iter().enumerate() {
            if d < self.nearest[i] {
                self.counts[self.owner[i]] -= 1;
                self.counts[cluster] += 1;
                self.nearest[i] = d;
                self.owner[i] = cluster;
            }
        }
    }
}

/// Σ_k q_k (1 − q_k)² of clusters of the given sizes among `m` draws.
fn penalty(sizes: impl Iterator<Item = usize>, m: f64) -> f64 {
    sizes
        .map(|n| {
            let q = n as f64 / m;
            q * (1.0 - q) * (1.0 - q)
        })
        .sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(xy: &[[f64; 2]]) -> Vec<Vec<f64>> {
        xy.iter().map(|p| p.to_vec()).collect()
    }

    #[test]
    fn centres_go_where_they_lower_the_risk_most() {
        // Nine draws near the origin, one 3 m away. The first centre is the one-median (the
        // middle of the nine); the far draw as second centre saves 0.3 m of mean distance for
        // 0.9·0.1² + 0.1·0.9² = 0.09 of penalty, more than any draw of the nine could.
        let mut xy: Vec<[f64; 2]> = (0..9).map(|i| [0.0, f64::from(i) * 0.01]).collect();
        xy.push([3.0, 0.0]);
        let two = min_risk_centres(&points(&xy), 2);
        assert_eq!(two, points(&[[0.0, 0.04], [3.0, 0.0]]));
        // Asked for more than lower the risk, it still fills K, with the draws that raise it
        // least, and never repeats a draw.
        let all = min_risk_centres(&points(&xy), 20);
        assert_eq!(all.len(), 10, "ten distinct draws");
    }

    #[test]
    fn the_first_centre_is_the_one_median_and_risk_falls_with_each_centre() {
        let xy = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [10.0, 0.0], [11.0, 0.0]];
        let features = points(&xy);
        let table = DistanceTable::new(&features);
        let first = min_risk_centres(&features, 1);
        assert_eq!(
            first,
            points(&[[2.0, 0.0]]),
            "least total distance: 1+2+8+9"
        );
        let mut state = Assignment::new(&table, 2);
        let before = state.risk();
        let with = state.risk_with(&table, 3, &mut Vec::new());
        state.add(&table, 3);
        assert!(
            (state.risk() - with).abs() < 1e-12,
            "risk_with predicts add"
        );
        assert!(with < before);
        assert_eq!(state.counts, vec![3, 2]);
    }
}
