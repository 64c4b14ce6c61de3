//! `SceneIndex`: the scenes of a batch and the precomputed index tensors for pooling and losses.
//!
//! A batch concatenates the agents of several scenes (SGAN's `seq_start_end`). Pooling works on all
//! ordered pairs (i, j) of a scene, i-major, j including i; the pairs of all scenes are concatenated, so
//! row `r` of scene `s` (P agents) is `offset_s + i·P + j` with `offset_s = Σ_{s' < s} P_{s'}²`. This is
//! also the row order of the NeuroSyM weight tensor (spec §5.1).
//!
//! # The max over neighbours, batched
//! After the pair MLP (`(Σ P², c)`) each ego needs the elementwise max over its P rows. Instead of a loop
//! over scenes, each ego's neighbour list is padded to `P_max` with a pointer to an extra all-zero row, the
//! rows are gathered into `(n, P_max, c)` and reduced with `max(1)`. This is **exact** because every pair
//! MLP ends in a ReLU (values ≥ 0) and the ego itself (j = i) is always present: the padding zeros can
//! never exceed the max of a non-empty set of non-negative values. When all scenes have the same size
//! there is no padding and the pair rows are already `(n, P, c)` in order, so the gather is skipped.

use candle_core::{DType, Device, Tensor};

use crate::{Error, Result};

/// Scenes of a batch (contiguous agent ranges) and the index tensors derived from them.
#[derive(Debug, Clone)]
pub struct SceneIndex {
    ranges: Vec<(usize, usize)>,
    pair_offsets: Vec<usize>,
    num_agents: usize,
    num_pairs: usize,
    max_size: usize,
    device: Device,
    /// (R,) u32: ego agent (global index) of each pair row.
    pair_ego: Tensor,
    /// (R,) u32: neighbour agent (global index) of each pair row.
    pair_neighbour: Tensor,
    /// (n·P_max,) u32 into the pair rows with the zero row at index R; `None` when all scenes have one size.
    max_gather: Option<Tensor>,
    /// (n,) u32: scene of each agent.
    agent_scene: Tensor,
    /// (S, n) f32: 1 where agent a belongs to scene s.
    membership: Tensor,
}

impl SceneIndex {
    /// Builds the index from `[start, end)` agent ranges (SGAN's `seq_start_end`).
    ///
    /// The ranges must be non-empty, start at 0 and be contiguous (`end_s = start_{s+1}`).
    pub fn new(ranges: &[(usize, usize)], device: &Device) -> Result<Self> {
        if ranges.is_empty() {
            return Err(Error::Input("a batch needs at least one scene".into()));
        }
        let mut expected_start = 0;
        for (s, &(start, end)) in ranges.iter().enumerate() {
            if start != expected_start || end <= start {
                return Err(Error::Input(format!(
                    "scene {s} has range [{start}, {end}); ranges must be non-empty, start at 0 and be \
                     contiguous (expected start {expected_start})"
                )));
            }
            expected_start = end;
        }
        let num_agents = expected_start;
        let max_size = ranges.iter().map(|(a, b)| b - a).max().unwrap_or(0);
        let uniform = ranges.iter().all(|(a, b)| b - a == max_size);

        let num_pairs: usize = ranges.iter().map(|(a, b)| (b - a) * (b - a)).sum();
        let mut pair_offsets = Vec::with_capacity(ranges.len());
        let mut ego = Vec::with_capacity(num_pairs);
        let mut neighbour = Vec::with_capacity(num_pairs);
        let mut gather = Vec::with_capacity(if uniform { 0 } else { num_agents * max_size });
        let mut agent_scene = Vec::with_capacity(num_agents);
        let mut membership = vec![0f32; ranges.len() * num_agents];
        let mut offset = 0usize;
        for (s, &(start, end)) in ranges.iter().enumerate() {
            let p = end - start;
            pair_offsets.push(offset);
            for i in 0..p {
                for j in 0..p {
                    ego.push(to_u32(start + i)?);
                    neighbour.push(to_u32(start + j)?);
                }
                if !uniform {
                    for j in 0..max_size {
                        let row = if j < p { offset + i * p + j } else { num_pairs };
                        gather.push(to_u32(row)?);
                    }
                }
                agent_scene.push(to_u32(s)?);
                membership[s * num_agents + start + i] = 1.0;
            }
            offset += p * p;
        }
        let max_gather = if uniform {
            None
        } else {
            Some(Tensor::from_vec(gather, num_agents * max_size, device)?)
        };
        Ok(Self {
            ranges: ranges.to_vec(),
            pair_offsets,
            num_agents,
            num_pairs,
            max_size,
            device: device.clone(),
            pair_ego: Tensor::from_vec(ego, num_pairs, device)?,
            pair_neighbour: Tensor::from_vec(neighbour, num_pairs, device)?,
            max_gather,
            agent_scene: Tensor::from_vec(agent_scene, num_agents, device)?,
            membership: Tensor::from_vec(membership, (ranges.len(), num_agents), device)?,
        })
    }

    /// Builds the index from consecutive scene sizes (`[P_0, P_1, …]`).
    pub fn from_sizes(sizes: &[usize], device: &Device) -> Result<Self> {
        let mut start = 0;
        let ranges: Vec<_> = sizes
            .iter()
            .map(|&p| {
                let r = (start, start + p);
                start += p;
                r
            })
            .collect();
        Self::new(&ranges, device)
    }

    /// Builds the index from an integer `(S, 2)` `seq_start_end` tensor (any integer dtype).
    pub fn from_seq_start_end(seq_start_end: &Tensor) -> Result<Self> {
        let rows = seq_start_end.to_dtype(DType::I64)?.to_vec2::<i64>()?;
        let ranges = rows
            .iter()
            .map(|r| match r.as_slice() {
                &[a, b] if a >= 0 && b >= 0 => Ok((a as usize, b as usize)),
                other => Err(Error::Input(format!("bad seq_start_end row {other:?}"))),
            })
            .collect::<Result<Vec<_>>>()?;
        Self::new(&ranges, seq_start_end.device())
    }

    /// The `[start, end)` agent range of each scene.
    pub fn ranges(&self) -> &[(usize, usize)] {
        &self.ranges
    }

    /// Number of scenes S.
    pub fn num_scenes(&self) -> usize {
        self.ranges.len()
    }

    /// Number of agents n (all scenes).
    pub fn num_agents(&self) -> usize {
        self.num_agents
    }

    /// Number of pair rows R = Σ P².
    pub fn num_pairs(&self) -> usize {
        self.num_pairs
    }

    /// First pair row of each scene (`offset_s`).
    pub fn pair_offsets(&self) -> &[usize] {
        &self.pair_offsets
    }

    /// The device the index tensors live on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// (R,) u32: the ego i (global agent index) of each pair row.
    pub fn pair_ego(&self) -> &Tensor {
        &self.pair_ego
    }

    /// (R,) u32: the neighbour j (global agent index) of each pair row.
    pub fn pair_neighbour(&self) -> &Tensor {
        &self.pair_neighbour
    }

    /// (n,) u32: the scene of each agent.
    pub fn agent_scene(&self) -> &Tensor {
        &self.agent_scene
    }

    /// (S, n) f32 one-hot membership matrix (row s has ones at the agents of scene s), for segment sums.
    pub fn membership(&self) -> &Tensor {
        &self.membership
    }

    /// Elementwise max over each ego's neighbours: `(R, c) -> (n, c)`.
    ///
    /// **Requires `pair_values ≥ 0`** (true after an MLP ending in ReLU): shorter scenes are padded with
    /// zeros, which is exact only for non-negative values (see the module docs).
    pub fn max_over_neighbours(&self, pair_values: &Tensor) -> Result<Tensor> {
        let (rows, c) = pair_values.dims2()?;
        if rows != self.num_pairs() {
            return Err(Error::Input(format!(
                "pair tensor has {rows} rows, the scene index has {} pairs",
                self.num_pairs()
            )));
        }
        let (n, p) = (self.num_agents, self.max_size);
        let gathered = match &self.max_gather {
            // (R = n·P, c) is already ego-major
            None => pair_values.clone(),
            Some(idx) => {
                let zero = Tensor::zeros((1, c), pair_values.dtype(), pair_values.device())?;
                // (R, c) ++ (1, c) -> (R + 1, c) -> (n·P_max, c)
                Tensor::cat(&[pair_values, &zero], 0)?.index_select(idx, 0)?
            }
        };
        // (n·P_max, c) -> (n, P_max, c) -> (n, c)
        Ok(gathered.reshape((n, p, c))?.max(1)?)
    }

    /// Sums per-agent values over each scene: `(…, n) -> (…, S)` (a matmul with the membership matrix).
    pub fn scene_sums(&self, per_agent: &Tensor) -> Result<Tensor> {
        let m = self.membership.t()?;
        if per_agent.rank() == 1 {
            // (n,) -> (1, n) -> (1, S) -> (S,)
            return Ok(per_agent.unsqueeze(0)?.matmul(&m)?.squeeze(0)?);
        }
        // (…, n) @ (n, S) -> (…, S)
        Ok(per_agent.broadcast_matmul(&m)?)
    }
}

fn to_u32(v: usize) -> Result<u32> {
    u32::try_from(v).map_err(|_| Error::Input(format!("index {v} does not fit in u32")))
}
