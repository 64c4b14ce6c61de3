//! `Mailbox`: the forecasts waiting for a stream worker, at most one per stream. Putting a
//! stream's forecast while an older one of the same stream still waits replaces it (the older
//! is stale: a newer frame superseded it) and says so, to be counted; streams are served in the
//! order they first became due, so one fast stream cannot starve the others.

use std::collections::{HashMap, VecDeque};
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};

struct State<T> {
    order: VecDeque<String>,
    latest: HashMap<String, T>,
    closed: bool,
}

/// Latest-wins forecast slots per stream. See the module docs.
pub struct Mailbox<T> {
    state: Mutex<State<T>>,
    changed: Condvar,
}

impl<T> std::fmt::Debug for Mailbox<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mailbox").finish_non_exhaustive()
    }
}

impl<T> Default for Mailbox<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T> Mailbox<T> {
    /// An open, empty mailbox.
    pub fn new() -> Self {
        Self {
            state: Mutex::new(State {
                order: VecDeque::new(),
                latest: HashMap::new(),
                closed: false,
            }),
            changed: Condvar::new(),
        }
    }

    fn lock(&self) -> MutexGuard<'_, State<T>> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Puts `item` as `stream`'s waiting forecast. Returns the one it replaced (stale), or
    /// `item` itself once the mailbox is closed; `None` when nothing was replaced.
    pub fn put(&self, stream: &str, item: T) -> Option<T> {
        let mut state = self.lock();
        if state.closed {
            return Some(item);
        }
        let replaced = state.latest.insert(stream.to_string(), item);
        if replaced.is_none() {
            state.order.push_back(stream.to_string());
        }
        drop(state);
        self.changed.notify_one();
        replaced
    }

    /// Waits for the next stream's forecast; `None` once closed and empty.
    pub fn take(&self) -> Option<(String, T)> {
        let mut state = self.lock();
        loop {
            while let Some(stream) = state.order.pop_front() {
                if let Some(item) = state.latest.remove(&stream) {
                    return Some((stream, item));
                }
            }
            if state.closed {
                return None;
            }
            state = self
                .changed
                .wait(state)
                .unwrap_or_else(PoisonError::into_inner);
        }
    }

    /// Refuses further puts and wakes every worker; waiting forecasts stay to be taken.
    pub fn close(&self) {
        self.lock().closed = true;
        self.changed.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_newer_forecast_replaces_the_waiting_one_and_order_is_kept() {
        let mailbox = Mailbox::new();
        assert_eq!(mailbox.put("a", 1), None);
        assert_eq!(mailbox.put("b", 10), None);
        assert_eq!(mailbox.put("a", 2), Some(1), "a's first frame is stale");
        mailbox.close();
        assert_eq!(mailbox.put("c", 5), Some(5), "closed");
        assert_eq!(mailbox.take(), Some(("a".to_string(), 2)));
        assert_eq!(mailbox.take(), Some(("b".to_string(), 10)));
        assert_eq!(mailbox.take(), None);
    }

    #[test]
    fn a_stream_taken_can_be_put_again() {
        let mailbox = Mailbox::new();
        assert_eq!(mailbox.put("a", 1), None);
        assert_eq!(mailbox.take(), Some(("a".to_string(), 1)));
        assert_eq!(
            mailbox.put("a", 2),
            None,
            "nothing waiting: nothing dropped"
        );
        mailbox.close();
        assert_eq!(mailbox.take(), Some(("a".to_string(), 2)));
    }
}
