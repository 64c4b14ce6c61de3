//! Replica discovery: the live set of servers, kept from their liveliness tokens
//! (`neurosym/v1/alive/<zid>`), and the round-robin choice of the replica for the next query.
//!
//! Zenoh routes a shared key to the nearest complete queryable and never spreads load, so the
//! client does: [`Discovery`] subscribes to the tokens with history (the tokens alive now are
//! delivered first, then every appearance and disappearance), and [`ReplicaSet`] hands out
//! the replicas in turn.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use neurosym_proto::keys;
use tokio::sync::watch;
use tracing::debug;
use zenoh::pubsub::Subscriber;
use zenoh::sample::{Sample, SampleKind};

use crate::error::{ClientError, Result};

/// The known replicas, in the order they appeared, with a round-robin cursor.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReplicaSet {
    zids: Vec<String>,
    cursor: usize,
}

impl ReplicaSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a replica; `false` if it was already known.
    pub fn insert(&mut self, zid: &str) -> bool {
        if self.zids.iter().any(|z| z == zid) {
            return false;
        }
        self.zids.push(zid.to_string());
        true
    }

    /// Drops a replica; `false` if it was not known. The rotation carries on with the
    /// replica that would have come next.
    pub fn remove(&mut self, zid: &str) -> bool {
        let Some(index) = self.zids.iter().position(|z| z == zid) else {
            return false;
        };
        self.zids.remove(index);
        if index < self.cursor {
            self.cursor -= 1;
        }
        if self.cursor >= self.zids.len() {
            self.cursor = 0;
        }
        true
    }

    /// The next replica in turn that is not in `exclude`, advancing the rotation past it;
    /// `None` when every known replica is excluded (or none is known).
    pub fn next(&mut self, exclude: &[String]) -> Option<String> {
        let n = self.zids.len();
        for step in 0..n {
            let index = (self.cursor + step) % n;
            if !exclude.contains(&self.zids[index]) {
                self.cursor = (index + 1) % n;
                return Some(self.zids[index].clone());
            }
        }
        None
    }

    /// The known replicas, in the order they appeared.
    pub fn zids(&self) -> &[String] {
        &self.zids
    }

    /// Number of known replicas.
    pub fn len(&self) -> usize {
        self.zids.len()
    }

    /// Whether no replica is known.
    pub fn is_empty(&self) -> bool {
        self.zids.is_empty()
    }
}

/// The shared replica set and the count watchers wait on.
#[derive(Debug)]
struct Shared {
    set: Mutex<ReplicaSet>,
    count: watch::Sender<usize>,
    /// Whether any replica was ever known (it stays `true` when they all go).
    seen: AtomicBool,
}

impl Shared {
    /// The set, also after a panic elsewhere (the set stays consistent: every change is one
    /// call on it).
    fn lock(&self) -> MutexGuard<'_, ReplicaSet> {
        self.set
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// A token appeared or went: update the set (on a zenoh callback thread).
    fn on_token(&self, sample: &Sample) {
        let key = sample.key_expr().as_str();
        let Some(zid) = keys::zid_from_alive_key(key) else {
            debug!(key, "ignoring a liveliness token that names no replica");
            return;
        };
        let mut set = self.lock();
        let changed = match sample.kind() {
            SampleKind::Put => {
                self.seen.store(true, Ordering::Relaxed);
                set.insert(zid)
            }
            SampleKind::Delete => set.remove(zid),
        };
        if changed {
            debug!(zid, kind = ?sample.kind(), replicas = set.len(), "replica set changed");
            self.count.send_replace(set.len());
        }
    }
}

/// The live replica set, kept up to date by a liveliness subscriber on
/// `neurosym/v1/alive/*` (dropping the `Discovery` undeclares it).
#[derive(Debug)]
pub struct Discovery {
    shared: Arc<Shared>,
    _subscriber: Subscriber<()>,
}

impl Discovery {
    /// Subscribes to the replicas' tokens on `session`, with history: the tokens alive now
    /// arrive shortly after this returns (see [`Discovery::wait_for`]).
    pub async fn start(session: &zenoh::Session) -> Result<Self> {
        let (count, _) = watch::channel(0);
        let shared = Arc::new(Shared {
            set: Mutex::new(ReplicaSet::new()),
            count,
            seen: AtomicBool::new(false),
        });
        let on_token = shared.clone();
        let subscriber = session
            .liveliness()
            .declare_subscriber(keys::ALIVE_ANY)
            .history(true)
            .callback(move |sample: Sample| on_token.on_token(&sample))
            .await
            .map_err(|e| {
                ClientError::zenoh(
                    format!("declaring the liveliness subscriber on {}", keys::ALIVE_ANY),
                    e,
                )
            })?;
        Ok(Self {
            shared,
            _subscriber: subscriber,
        })
    }

    /// The next replica in turn that is not in `exclude`.
    pub fn next(&self, exclude: &[String]) -> Option<String> {
        self.shared.lock().next(exclude)
    }

    /// The next replica in turn that is not in `exclude`, waiting up to `timeout` for one to
    /// appear when none is known now (a replica restarting, or every token dropped while the
    /// router restarts); `None` if none appeared in time.
    pub async fn wait_next(&self, exclude: &[String], timeout: Duration) -> Option<String> {
        let mut changes = self.shared.count.subscribe();
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            // Checked after subscribing, so a change between the check and the wait is seen.
            if let Some(zid) = self.next(exclude) {
                return Some(zid);
            }
            match tokio::time::timeout_at(deadline, changes.changed()).await {
                Ok(Ok(())) => {}
                // Out of time (the sender lives in `self.shared`, so `changed` cannot fail).
                Ok(Err(_)) | Err(_) => return self.next(exclude),
            }
        }
    }

    /// Whether a replica was ever known, even if none is now (they went, or the router that
    /// relayed their tokens restarted).
    pub fn has_seen_replicas(&self) -> bool {
        self.shared.seen.load(Ordering::Relaxed)
    }

    /// The known replicas now.
    pub fn replicas(&self) -> Vec<String> {
        self.shared.lock().zids().to_vec()
    }

    /// Waits until at least `n` replicas are known or `timeout` passes; returns how many are
    /// known then.
    pub async fn wait_for(&self, n: usize, timeout: Duration) -> usize {
        let mut count = self.shared.count.subscribe();
        // The sender lives in `self.shared`, so `wait_for` only returns on the condition.
        let _ = tokio::time::timeout(timeout, count.wait_for(|c| *c >= n)).await;
        self.shared.lock().len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(zids: &[&str]) -> ReplicaSet {
        let mut s = ReplicaSet::new();
        for z in zids {
            assert!(s.insert(z));
        }
        s
    }

    #[test]
    fn next_rotates_through_replicas() {
        let mut s = set(&["a", "b", "c"]);
        let picks: Vec<_> = (0..6).filter_map(|_| s.next(&[])).collect();
        assert_eq!(picks, ["a", "b", "c", "a", "b", "c"]);
        assert!(!s.insert("b"), "a known replica is not added twice");
        assert_eq!(ReplicaSet::new().next(&[]), None);
    }

    #[test]
    fn next_skips_excluded_replicas() {
        let mut s = set(&["a", "b", "c"]);
        assert_eq!(s.next(&["a".into()]).as_deref(), Some("b"));
        assert_eq!(s.next(&["c".into()]).as_deref(), Some("a"));
        let all: Vec<String> = ["a", "b", "c"].map(String::from).into();
        assert_eq!(s.next(&all), None);
    }

    #[test]
    fn remove_keeps_the_rotation_going() {
        let mut s = set(&["a", "b", "c"]);
        assert_eq!(s.next(&[]).as_deref(), Some("a"));
        assert_eq!(s.next(&[]).as_deref(), Some("b"));
        // "c" is next; removing "a" (before the cursor) must not skip it.
        assert!(s.remove("a"));
        assert_eq!(s.next(&[]).as_deref(), Some("c"));
        assert_eq!(s.next(&[]).as_deref(), Some("b"));
        // Removing the replica at the cursor moves on to the one after it.
        assert!(s.remove("c"));
        assert!(!s.remove("c"));
        assert_eq!(s.next(&[]).as_deref(), Some("b"));
        assert!(s.remove("b"));
        assert!(s.is_empty());
        assert_eq!(s.next(&[]), None);
    }
}
