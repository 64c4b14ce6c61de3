//! `Owners`: which replica serves which stream. Every replica subscribes to
//! `neurosym/v1/observe/*`, so without a rule each frame would be forecast by all of them and a
//! stream's subscribers would get every forecast once per replica. Each stream has one owner
//! instead: the live replica (its liveliness token `neurosym/v1/alive/<zid>`, this one included)
//! with the highest rendezvous hash of the stream's name and its zid (XXH3, the same on every
//! replica and release). When a replica goes, only its streams move (to the replica next in
//! their ranking, which starts them with a clean history); when one comes, only the streams it
//! now ranks first move to it.

use std::collections::BTreeSet;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use anyhow::anyhow;
use neurosym_proto::keys;
use tracing::debug;
use xxhash_rust::xxh3::xxh3_64;
use zenoh::pubsub::Subscriber;
use zenoh::sample::{Sample, SampleKind};

/// The live replicas, kept from their liveliness tokens.
pub struct Owners {
    me: String,
    others: Arc<Mutex<BTreeSet<String>>>,
    _tokens: Subscriber<()>,
}

impl std::fmt::Debug for Owners {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Owners")
            .field("me", &self.me)
            .field("others", &*lock(&self.others))
            .finish()
    }
}

impl Owners {
    /// Subscribes (with history) to the replicas' tokens; `me` is this replica's zid.
    pub async fn start(session: &zenoh::Session, me: &str) -> anyhow::Result<Self> {
        let others = Arc::new(Mutex::new(BTreeSet::new()));
        let (set, mine) = (others.clone(), me.to_string());
        let tokens = session
            .liveliness()
            .declare_subscriber(keys::ALIVE_ANY)
            .history(true)
            .callback(move |sample: Sample| on_token(&set, &mine, &sample))
            .await
            .map_err(|e| anyhow!("cannot subscribe to {}: {e}", keys::ALIVE_ANY))?;
        Ok(Self {
            me: me.to_string(),
            others,
            _tokens: tokens,
        })
    }

    /// Whether this replica serves `stream` now.
    pub fn owns(&self, stream: &str) -> bool {
        let others = lock(&self.others);
        owner(
            stream,
            others.iter().map(String::as_str).chain([self.me.as_str()]),
        ) == Some(&self.me)
    }
}

fn on_token(set: &Mutex<BTreeSet<String>>, me: &str, sample: &Sample) {
    let Some(zid) = keys::zid_from_alive_key(sample.key_expr().as_str()) else {
        return;
    };
    if zid == me {
        return;
    }
    let mut set = lock(set);
    let changed = match sample.kind() {
        SampleKind::Put => set.insert(zid.to_string()),
        SampleKind::Delete => set.remove(zid),
    };
    if changed {
        debug!(
            replica = zid,
            live_others = set.len(),
            "the stream owners changed"
        );
    }
}

/// The owner of `stream` among `replicas`: the highest rendezvous hash (ties, which would need
/// a 64-bit collision, to the larger zid); `None` when there are none.
pub fn owner<'a>(stream: &str, replicas: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    replicas
        .into_iter()
        .max_by_key(|zid| (rank(stream, zid), *zid))
}

/// The rendezvous hash of `stream` at replica `zid` (a 0 byte between them: neither name can
/// hold one, so no two pairs hash the same bytes).
fn rank(stream: &str, zid: &str) -> u64 {
    let mut bytes = Vec::with_capacity(stream.len() + zid.len() + 1);
    bytes.extend_from_slice(stream.as_bytes());
    bytes.push(0);
    bytes.extend_from_slice(zid.as_bytes());
    xxh3_64(&bytes)
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

#[cfg(test)]
mod tests {
    use super::*;

    const REPLICAS: [&str; 3] = ["a1b2", "c3d4", "e5f6"];

    fn streams() -> impl Iterator<Item = String> {
        (0..3000).map(|i| format!("robot-{i}"))
    }

    #[test]
    fn every_stream_has_one_owner_whatever_the_order() {
        for s in streams().take(50) {
            let forward = owner(&s, REPLICAS);
            let backward = owner(&s, REPLICAS.iter().rev().copied());
            assert_eq!(forward, backward, "{s}");
            assert!(forward.is_some());
        }
        assert_eq!(owner("x", std::iter::empty()), None);
    }

    #[test]
    fn streams_spread_evenly() {
        let mut counts = [0usize; 3];
        for s in streams() {
            let o = owner(&s, REPLICAS).unwrap_or_default();
            let i = REPLICAS.iter().position(|r| *r == o).unwrap_or(0);
            counts[i] += 1;
        }
        // 3000 streams over 3 replicas: 1000 each, within a few standard deviations (~26).
        assert!(
            counts.iter().all(|&c| (900..=1100).contains(&c)),
            "{counts:?}"
        );
    }

    #[test]
    fn a_replica_leaving_moves_only_its_streams() {
        for s in streams().take(500) {
            let before = owner(&s, REPLICAS).unwrap_or_default();
            let after = owner(&s, REPLICAS[..2].iter().copied()).unwrap_or_default();
            if before != REPLICAS[2] {
                assert_eq!(before, after, "{s} moved though its owner stayed");
            }
        }
    }
}
