//! `Inbox`: the bounded queue between the observation subscriber (zenoh's threads) and the
//! stream thread. Pushing never blocks: when the inbox is full, the *oldest* waiting frame is
//! dropped for the new one and handed back to be counted, so a server that falls behind reads
//! the freshest frames and never queues without bound.

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

/// What [`Inbox::pop_timeout`] found.
#[derive(Debug, PartialEq, Eq)]
pub enum Popped<T> {
    /// The oldest waiting item.
    Item(T),
    /// Nothing arrived within the wait.
    Empty,
    /// The inbox is closed and drained.
    Closed,
}

struct State<T> {
    items: VecDeque<T>,
    closed: bool,
}

/// A bounded drop-oldest multi-producer queue. See the module docs.
pub struct Inbox<T> {
    state: Mutex<State<T>>,
    changed: Condvar,
    capacity: usize,
}

impl<T> std::fmt::Debug for Inbox<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Inbox")
            .field("capacity", &self.capacity)
            .finish_non_exhaustive()
    }
}

impl<T> Inbox<T> {
    /// An open inbox holding at most `capacity` (at least 1) items.
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Self {
            state: Mutex::new(State {
                items: VecDeque::with_capacity(capacity),
                closed: false,
            }),
            changed: Condvar::new(),
            capacity,
        }
    }

    fn lock(&self) -> MutexGuard<'_, State<T>> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Queues `item`. Returns the item that was dropped to make room (the oldest waiting one),
    /// or `item` itself when the inbox is closed; `None` when nothing was dropped.
    pub fn push(&self, item: T) -> Option<T> {
        let mut state = self.lock();
        if state.closed {
            return Some(item);
        }
        let dropped = if state.items.len() >= self.capacity {
            state.items.pop_front()
        } else {
            None
        };
        state.items.push_back(item);
        drop(state);
        self.changed.notify_one();
        dropped
    }

    /// Waits up to `wait` for the oldest item.
    pub fn pop_timeout(&self, wait: Duration) -> Popped<T> {
        let mut state = self.lock();
        let deadline = std::time::Instant::now() + wait;
        loop {
            if let Some(item) = state.items.pop_front() {
                return Popped::Item(item);
            }
            if state.closed {
                return Popped::Closed;
            }
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                return Popped::Empty;
            }
            state = self
                .changed
                .wait_timeout(state, left)
                .unwrap_or_else(PoisonError::into_inner)
                .0;
        }
    }

    /// Refuses further pushes and wakes the reader; waiting items stay to be drained.
    pub fn close(&self) {
        self.lock().closed = true;
        self.changed.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_inbox_drops_the_oldest_and_keeps_the_newest() {
        let inbox = Inbox::new(2);
        assert_eq!(inbox.push(1), None);
        assert_eq!(inbox.push(2), None);
        assert_eq!(inbox.push(3), Some(1));
        assert_eq!(inbox.push(4), Some(2));
        let wait = Duration::from_millis(1);
        assert_eq!(inbox.pop_timeout(wait), Popped::Item(3));
        assert_eq!(inbox.pop_timeout(wait), Popped::Item(4));
        assert_eq!(inbox.pop_timeout(wait), Popped::Empty);
    }

    #[test]
    fn a_closed_inbox_drains_then_says_closed_and_refuses_pushes() {
        let inbox = Inbox::new(4);
        assert_eq!(inbox.push("a"), None);
        inbox.close();
        assert_eq!(inbox.push("b"), Some("b"));
        let wait = Duration::from_secs(5);
        assert_eq!(inbox.pop_timeout(wait), Popped::Item("a"));
        assert_eq!(inbox.pop_timeout(wait), Popped::Closed);
    }
}
