//! Replicas that have gone silent: a replica with queries out and no reply of any kind for longer
//! than [`SILENT_AFTER`] is passed over when the next predict picks a replica, until it answers
//! again.
//!
//! A replica whose link is cut stays known until its liveliness lease expires (3 s in
//! `deploy/*.json5`), and every query sent to it meanwhile waits out its whole timeout before its
//! retry. Under load that is thousands of queries, whose retries then arrive together at the
//! replicas left. A live replica answers within a forward and its queue (milliseconds; even one
//! throttled to a quarter of a core keeps answering), so a fifth of a second without any reply
//! while queries are out marks it silent; new queries go elsewhere at once, and only those
//! already sent to it wait for their timeout and retry. When every known replica is silent, the
//! rotation ignores silence (a silent replica may still be the only one alive).

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How long a replica with queries out may go without any reply before it is passed over.
pub const SILENT_AFTER: Duration = Duration::from_millis(200);

/// One replica's queries out and replies.
#[derive(Debug, Clone, Copy)]
struct Watch {
    /// Queries sent and not yet ended (replied, timed out or failed).
    outstanding: usize,
    /// Since when the replica has had queries out without any reply (`None`: none out).
    waiting_since: Option<Instant>,
}

/// The replicas' silences, shared by every predict of a client.
#[derive(Debug, Default)]
pub struct Silences {
    watches: Mutex<HashMap<String, Watch>>,
}

impl Silences {
    /// A query is sent to `zid`.
    pub fn sent(&self, zid: &str, now: Instant) {
        let mut w = self.lock();
        let watch = w.entry(zid.to_string()).or_insert(Watch {
            outstanding: 0,
            waiting_since: None,
        });
        watch.outstanding += 1;
        watch.waiting_since.get_or_insert(now);
    }

    /// A query to `zid` ended: with a reply from it (`replied`, a forecast or an error reply) the
    /// replica is heard from now; without (a timeout) its silence goes on.
    pub fn ended(&self, zid: &str, replied: bool, now: Instant) {
        let mut w = self.lock();
        let Some(watch) = w.get_mut(zid) else { return };
        watch.outstanding = watch.outstanding.saturating_sub(1);
        if watch.outstanding == 0 {
            watch.waiting_since = None;
        } else if replied {
            watch.waiting_since = Some(now);
        }
    }

    /// The replicas silent at `now` (queries out, no reply for longer than [`SILENT_AFTER`]).
    pub fn silent(&self, now: Instant) -> Vec<String> {
        self.lock()
            .iter()
            .filter(|(_, w)| {
                w.waiting_since
                    .is_some_and(|t| now.saturating_duration_since(t) > SILENT_AFTER)
            })
            .map(|(zid, _)| zid.clone())
            .collect()
    }

    /// Starts watching one query sent to `zid` now; the query ends when the [`QueryWatch`] ends
    /// or is dropped (then as without a reply).
    pub fn watch(&self, zid: &str) -> QueryWatch<'_> {
        self.sent(zid, Instant::now());
        QueryWatch {
            silences: self,
            zid: zid.to_string(),
            ended: false,
        }
    }

    /// Forgets replicas not in `known` (gone from discovery).
    pub fn retain(&self, known: &[String]) {
        self.lock().retain(|zid, _| known.contains(zid));
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<String, Watch>> {
        self.watches
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// One query out to a replica ([`Silences::watch`]).
#[derive(Debug)]
pub struct QueryWatch<'a> {
    silences: &'a Silences,
    zid: String,
    ended: bool,
}

impl QueryWatch<'_> {
    /// The query ended, with a reply from the replica or not.
    pub fn end(mut self, replied: bool) {
        self.silences.ended(&self.zid, replied, Instant::now());
        self.ended = true;
    }
}

impl Drop for QueryWatch<'_> {
    fn drop(&mut self) {
        if !self.ended {
            self.silences.ended(&self.zid, false, Instant::now());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_replica_without_replies_goes_silent_and_a_reply_ends_it() {
        let s = Silences::default();
        let t0 = Instant::now();
        s.sent("a", t0);
        s.sent("b", t0);
        assert!(s.silent(t0 + SILENT_AFTER / 2).is_empty());
        // b answers, a does not
        s.ended("b", true, t0 + Duration::from_millis(5));
        let later = t0 + SILENT_AFTER * 2;
        assert_eq!(s.silent(later), vec!["a".to_string()]);
        // more queries to a keep it silent; a timeout does not end the silence
        s.sent("a", later);
        s.ended("a", false, later);
        assert_eq!(s.silent(later), vec!["a".to_string()]);
        // a reply from a while one is still out: heard from now
        s.ended("a", true, later);
        assert!(s.silent(later + SILENT_AFTER / 2).is_empty());
        // nothing out: never silent
        assert!(s.silent(later + SILENT_AFTER * 10).is_empty());
    }

    #[test]
    fn a_dropped_watch_ends_its_query() {
        let s = Silences::default();
        drop(s.watch("a"));
        // nothing out any more: never silent, however long it stays idle
        assert!(s.silent(Instant::now() + SILENT_AFTER * 10).is_empty());
        let w = s.watch("a");
        w.end(true);
        assert!(s.silent(Instant::now() + SILENT_AFTER * 10).is_empty());
    }

    #[test]
    fn busy_replicas_that_keep_answering_are_not_silent() {
        let s = Silences::default();
        let t0 = Instant::now();
        for i in 0..100u32 {
            let t = t0 + Duration::from_millis(u64::from(i) * 10);
            s.sent("a", t);
            s.sent("a", t);
            s.ended("a", true, t + Duration::from_millis(1));
        }
        assert!(s.silent(t0 + Duration::from_millis(1000)).is_empty());
        s.retain(&[]);
        assert!(s.silent(t0 + Duration::from_secs(60)).is_empty());
    }
}
