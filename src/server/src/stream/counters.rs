//! `StreamCounters`: the streaming mode's counters and gauges, summarised as the `streams`
//! block of the stats reply.

use std::sync::atomic::{AtomicU64, Ordering};

use neurosym_proto::{FrameCounts, StreamStats};

use crate::stats::ServerStats;

/// Counters of the streaming mode since start, and gauges of now.
#[derive(Debug, Default)]
pub struct StreamCounters {
    /// Frames received.
    pub received: AtomicU64,
    /// Frames added to a history.
    pub accepted: AtomicU64,
    /// Frames refused with an error.
    pub rejected: AtomicU64,
    /// Frames dropped unread (inbox full, or after shutdown began).
    pub dropped: AtomicU64,
    /// Frames of streams another replica owns, left to it.
    pub elsewhere: AtomicU64,
    /// Forecasts superseded before a worker took them.
    pub forecasts_dropped: AtomicU64,
    /// Agents dropped unseen.
    pub agents_expired: AtomicU64,
    /// Streams dropped idle.
    pub streams_expired: AtomicU64,
    /// Gauge: streams now.
    pub streams: AtomicU64,
    /// Gauge: agents now.
    pub agents: AtomicU64,
    /// Gauge: estimated history bytes now.
    pub memory: AtomicU64,
    /// Forecasts published (`ok`) and forecast errors published, by code, with latencies.
    pub forecasts: ServerStats,
}

/// Adds `n` to a counter.
pub fn add(counter: &AtomicU64, n: usize) {
    counter.fetch_add(n as u64, Ordering::Relaxed);
}

impl StreamCounters {
    /// The stats block.
    pub fn summary(&self) -> StreamStats {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        StreamStats {
            streams: u32::try_from(get(&self.streams)).unwrap_or(u32::MAX),
            agents: u32::try_from(get(&self.agents)).unwrap_or(u32::MAX),
            memory_bytes: get(&self.memory),
            frames: FrameCounts {
                received: get(&self.received),
                accepted: get(&self.accepted),
                rejected: get(&self.rejected),
                dropped: get(&self.dropped),
                elsewhere: get(&self.elsewhere),
            },
            forecasts: self.forecasts.outcomes(),
            forecasts_dropped: get(&self.forecasts_dropped),
            agents_expired: get(&self.agents_expired),
            streams_expired: get(&self.streams_expired),
            latency_us: self.forecasts.latency(),
        }
    }
}
