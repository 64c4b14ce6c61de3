//! `BatchQueue`: the server's one bounded queue type, and the batching rule. It is the predict
//! queue between the entry points (zenoh queries, stream frames) and the inference workers, and
//! the stream inbox between the observation subscriber and the stream thread.
//!
//! Three push policies, none of which blocks:
//! - **reject new** ([`BatchQueue::try_push`]): a full queue hands the item back so the caller can
//!   answer `overloaded` at once (predict queries);
//! - **latest per key** ([`BatchQueue::push_replacing`]): an item that matches a waiting one
//!   (the same stream) takes its place in line and hands the stale one back; otherwise as reject
//!   new (stream forecasts: a newer frame supersedes a forecast not yet started);
//! - **drop oldest** ([`BatchQueue::push_dropping_oldest`]): a full queue drops its oldest item
//!   for the new one and hands it back (the stream inbox: a server that falls behind reads the
//!   freshest frames).
//!
//!  A worker `pop`s the oldest item, then `take_matching` adds queued items
//! that can share its forward pass (same model), oldest first, up to the batch size; with a
//! non-zero wait it waits that long for more matching items, otherwise it takes only what is
//! already there (no added latency when idle). After `close`, pushes fail and workers drain
//! what is left.
//!
//! Waking: a push wakes one waiting worker, not all of them, unless a worker is waiting in
//! `take_matching` for more items of its batch (then all, since that one may not want the item
//! while an idle one would). With one item per push and idle workers waiting in `pop`, waking
//! every worker only made the others wake, find the queue empty and sleep again: two context
//! switches per query per extra worker (docs/performance.md, "Hops per query").

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

/// Why an item was not queued; the item comes back.
#[derive(Debug)]
pub enum PushError<T> {
    /// The queue is at capacity.
    Full(T),
    /// The queue is closed (shutting down).
    Closed(T),
}

/// What [`BatchQueue::pop_timeout`] found.
#[derive(Debug, PartialEq, Eq)]
pub enum Popped<T> {
    /// The oldest waiting item.
    Item(T),
    /// Nothing arrived within the wait.
    Empty,
    /// The queue is closed and drained.
    Closed,
}

#[derive(Debug)]
struct State<T> {
    items: VecDeque<T>,
    closed: bool,
    /// Workers waiting in `take_matching` for more items of their batch.
    batch_waiters: usize,
}

/// A bounded multi-producer, multi-consumer queue with batch takes. See the module docs.
#[derive(Debug)]
pub struct BatchQueue<T> {
    state: Mutex<State<T>>,
    changed: Condvar,
    capacity: usize,
}

impl<T> BatchQueue<T> {
    /// An open queue holding at most `capacity` (at least 1) items.
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Self {
            state: Mutex::new(State {
                items: VecDeque::with_capacity(capacity),
                closed: false,
                batch_waiters: 0,
            }),
            changed: Condvar::new(),
            capacity,
        }
    }

    fn lock(&self) -> MutexGuard<'_, State<T>> {
        // Nothing panics while the lock is held; if something did, the deque is still sound.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The capacity.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Items waiting now.
    pub fn len(&self) -> usize {
        self.lock().items.len()
    }

    /// Queues `item` unless the queue is full or closed; never blocks.
    pub fn try_push(&self, item: T) -> Result<(), PushError<T>> {
        let mut state = self.lock();
        if state.closed {
            return Err(PushError::Closed(item));
        }
        if state.items.len() >= self.capacity {
            return Err(PushError::Full(item));
        }
        state.items.push_back(item);
        let batch_waiters = state.batch_waiters;
        drop(state);
        if batch_waiters > 0 {
            // A worker collecting a batch may not want this item while an idle one would.
            self.changed.notify_all();
        } else {
            // Only idle workers wait, and any of them takes it.
            self.changed.notify_one();
        }
        Ok(())
    }

    /// Queues `item` in the place of the waiting item for which `same` holds (handing that one
    /// back as `Ok(Some(stale))`), else at the back as [`BatchQueue::try_push`] does.
    pub fn push_replacing(
        &self,
        item: T,
        same: impl Fn(&T) -> bool,
    ) -> Result<Option<T>, PushError<T>> {
        let mut state = self.lock();
        if state.closed {
            return Err(PushError::Closed(item));
        }
        if let Some(slot) = state.items.iter_mut().find(|waiting| same(waiting)) {
            return Ok(Some(std::mem::replace(slot, item)));
        }
        drop(state);
        self.try_push(item).map(|()| None)
    }

    /// Queues `item`, dropping the oldest waiting item when full. Returns the dropped item, or
    /// `item` itself once the queue is closed; `None` when nothing was dropped.
    pub fn push_dropping_oldest(&self, item: T) -> Option<T> {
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
        let deadline = Instant::now() + wait;
        let mut state = self.lock();
        loop {
            if let Some(item) = state.items.pop_front() {
                return Popped::Item(item);
            }
            if state.closed {
                return Popped::Closed;
            }
            let left = deadline.saturating_duration_since(Instant::now());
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

    /// Refuses further pushes and wakes every waiting worker; queued items stay to be drained.
    pub fn close(&self) {
        self.lock().closed = true;
        self.changed.notify_all();
    }

    /// Waits for the oldest item; `None` once the queue is closed and empty.
    pub fn pop(&self) -> Option<T> {
        let mut state = self.lock();
        loop {
            if let Some(item) = state.items.pop_front() {
                return Some(item);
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

    /// Moves queued items for which `matches` holds into `batch`, oldest first, until `batch`
    /// has `max` items. With `wait > 0`, waits up to `wait` for more matching items while the
    /// batch is not full (never once the queue is closed).
    pub fn take_matching(
        &self,
        batch: &mut Vec<T>,
        max: usize,
        wait: Duration,
        mut matches: impl FnMut(&T) -> bool,
    ) {
        let deadline = Instant::now() + wait;
        let mut state = self.lock();
        loop {
            let mut i = 0;
            while batch.len() < max && i < state.items.len() {
                if matches(&state.items[i]) {
                    if let Some(item) = state.items.remove(i) {
                        batch.push(item);
                    }
                } else {
                    i += 1;
                }
            }
            let now = Instant::now();
            if batch.len() >= max || state.closed || now >= deadline {
                break;
            }
            state.batch_waiters += 1;
            state = self
                .changed
                .wait_timeout(state, deadline - now)
                .unwrap_or_else(PoisonError::into_inner)
                .0;
            state.batch_waiters -= 1;
        }
        let others_waiting = !state.items.is_empty();
        drop(state);
        if others_waiting {
            // Items this batch did not take: make sure an idle worker sees them.
            self.changed.notify_one();
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;

    #[test]
    fn a_full_queue_dropping_the_oldest_keeps_the_newest() {
        let q = BatchQueue::new(2);
        assert_eq!(q.push_dropping_oldest(1), None);
        assert_eq!(q.push_dropping_oldest(2), None);
        assert_eq!(q.push_dropping_oldest(3), Some(1));
        assert_eq!(q.push_dropping_oldest(4), Some(2));
        let wait = Duration::from_millis(1);
        assert_eq!(q.pop_timeout(wait), Popped::Item(3));
        assert_eq!(q.pop_timeout(wait), Popped::Item(4));
        assert_eq!(q.pop_timeout(wait), Popped::Empty);
        q.close();
        assert_eq!(q.push_dropping_oldest(5), Some(5), "closed");
        assert_eq!(q.pop_timeout(wait), Popped::Closed);
    }

    #[test]
    fn a_newer_item_of_a_key_replaces_the_waiting_one_in_its_place() {
        let q = BatchQueue::new(2);
        let key = |k: &'static str| move |item: &(&str, i32)| item.0 == k;
        assert!(matches!(q.push_replacing(("a", 1), key("a")), Ok(None)));
        assert!(matches!(q.push_replacing(("b", 10), key("b")), Ok(None)));
        assert!(matches!(
            q.push_replacing(("a", 2), key("a")),
            Ok(Some(("a", 1)))
        ));
        assert!(matches!(
            q.push_replacing(("c", 5), key("c")),
            Err(PushError::Full(("c", 5)))
        ));
        assert_eq!(
            (q.pop(), q.pop()),
            (Some(("a", 2)), Some(("b", 10))),
            "a kept its place"
        );
        assert!(
            matches!(q.push_replacing(("a", 3), key("a")), Ok(None)),
            "a taken: queued anew"
        );
        q.close();
        assert!(matches!(
            q.push_replacing(("a", 4), key("a")),
            Err(PushError::Closed(_))
        ));
    }

    #[test]
    fn full_and_closed_queues_hand_items_back() {
        let q = BatchQueue::new(2);
        assert!(q.try_push(1).is_ok() && q.try_push(2).is_ok());
        assert!(matches!(q.try_push(3), Err(PushError::Full(3))));
        q.close();
        assert!(matches!(q.try_push(4), Err(PushError::Closed(4))));
        assert_eq!((q.pop(), q.pop(), q.pop()), (Some(1), Some(2), None));
    }

    #[test]
    fn batches_take_matching_items_in_order_up_to_max() {
        let q = BatchQueue::new(16);
        for x in [10, 21, 12, 14, 23, 16] {
            assert!(q.try_push(x).is_ok());
        }
        let first = q.pop().expect("queued");
        let mut batch = vec![first];
        q.take_matching(&mut batch, 3, Duration::ZERO, |x| x / 10 == first / 10);
        assert_eq!(batch, vec![10, 12, 14]);
        assert_eq!(q.len(), 3);
        let first = q.pop().expect("queued");
        let mut batch = vec![first];
        q.take_matching(&mut batch, 8, Duration::ZERO, |x| x / 10 == first / 10);
        assert_eq!(batch, vec![21, 23]);
        assert_eq!(q.pop(), Some(16));
    }

    #[test]
    fn a_batch_wait_collects_late_items_and_ends_at_the_deadline() {
        let q = Arc::new(BatchQueue::new(8));
        let pusher = {
            let q = q.clone();
            std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(20));
                let _ = q.try_push(2);
            })
        };
        let mut batch = vec![1];
        let start = Instant::now();
        q.take_matching(&mut batch, 2, Duration::from_secs(5), |_| true);
        assert_eq!(batch, vec![1, 2]);
        assert!(
            start.elapsed() < Duration::from_secs(4),
            "woke on the push, not the deadline"
        );
        let _ = pusher.join();
        let start = Instant::now();
        q.take_matching(&mut batch, 8, Duration::from_millis(30), |_| true);
        assert!(start.elapsed() >= Duration::from_millis(30));
        assert_eq!(batch.len(), 2);
    }

    /// Waits until `done` holds (polling), at most 5 s.
    fn eventually(done: impl Fn() -> bool) -> bool {
        let until = Instant::now() + Duration::from_secs(5);
        while !done() {
            if Instant::now() >= until {
                return false;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        true
    }

    #[test]
    fn each_push_reaches_an_idle_worker() {
        // Waking one worker per push must not strand an item while a worker sleeps.
        let q: Arc<BatchQueue<u32>> = Arc::new(BatchQueue::new(64));
        let (tx, rx) = std::sync::mpsc::channel();
        let workers: Vec<_> = (0..3)
            .map(|_| {
                let (q, tx) = (q.clone(), tx.clone());
                std::thread::spawn(move || {
                    while let Some(x) = q.pop() {
                        let _ = tx.send(x);
                    }
                })
            })
            .collect();
        drop(tx);
        for round in 0..20u32 {
            // Bursts of 1–3 items, each burst while every worker is idle.
            let burst: Vec<u32> = (0..round % 3 + 1).map(|i| round * 10 + i).collect();
            for &x in &burst {
                assert!(q.try_push(x).is_ok());
            }
            let mut got: Vec<u32> = burst
                .iter()
                .filter_map(|_| rx.recv_timeout(Duration::from_secs(5)).ok())
                .collect();
            got.sort_unstable();
            assert_eq!(got, burst, "round {round}: every pushed item is taken");
        }
        q.close();
        for w in workers {
            assert!(w.join().is_ok());
        }
    }

    #[test]
    fn a_batch_waiter_gets_its_item_while_an_idle_worker_sleeps() {
        let q: Arc<BatchQueue<u32>> = Arc::new(BatchQueue::new(8));
        let idle = {
            let q = q.clone();
            std::thread::spawn(move || q.pop())
        };
        let collector = {
            let q = q.clone();
            std::thread::spawn(move || {
                let mut batch = vec![1];
                q.take_matching(&mut batch, 2, Duration::from_secs(5), |x| x % 2 == 1);
                batch
            })
        };
        assert!(
            eventually(|| q.lock().batch_waiters == 1),
            "the collector waits for its batch"
        );
        // Even, so only the idle worker wants it; then odd, for the collector.
        assert!(q.try_push(2).is_ok());
        assert!(eventually(|| q.len() == 0), "the idle worker took 2");
        let start = Instant::now();
        assert!(q.try_push(3).is_ok());
        assert_eq!(collector.join().ok(), Some(vec![1, 3]));
        assert!(
            start.elapsed() < Duration::from_secs(4),
            "woken by the push, not its deadline"
        );
        assert_eq!(idle.join().ok(), Some(Some(2)));
    }

    #[test]
    fn closing_wakes_a_waiting_worker() {
        let q: Arc<BatchQueue<u8>> = Arc::new(BatchQueue::new(1));
        let worker = {
            let q = q.clone();
            std::thread::spawn(move || q.pop())
        };
        std::thread::sleep(Duration::from_millis(20));
        q.close();
        assert_eq!(worker.join().ok(), Some(None));
    }
}
