//! The queue between the readers and the detector: bounded, and when full it drops the oldest
//! waiting item, so a reader never blocks and the detector always works on the newest scans.

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::Duration;

/// A bounded queue that drops its oldest item when a push finds it full.
pub struct DropOldest<T> {
    state: Mutex<State<T>>,
    ready: Condvar,
    capacity: usize,
}

struct State<T> {
    items: VecDeque<T>,
    dropped: u64,
    closed: bool,
}

/// What [`DropOldest::pop`] found.
#[derive(Debug, PartialEq)]
pub enum Pop<T> {
    /// The oldest waiting item.
    Item(T),
    /// Nothing arrived within the timeout.
    Timeout,
    /// The queue is closed and empty.
    Closed,
}

impl<T> DropOldest<T> {
    /// A queue holding at most `capacity` items (at least one).
    pub fn new(capacity: usize) -> Self {
        Self {
            state: Mutex::new(State {
                items: VecDeque::new(),
                dropped: 0,
                closed: false,
            }),
            ready: Condvar::new(),
            capacity: capacity.max(1),
        }
    }

    fn lock(&self) -> MutexGuard<'_, State<T>> {
        // A panicking holder leaves consistent data (every update is one step): go on.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Adds `item`; when the queue is full the oldest waiting item is dropped and counted.
    /// Returns whether one was dropped. A closed queue drops `item` itself.
    pub fn push(&self, item: T) -> bool {
        let mut s = self.lock();
        if s.closed {
            s.dropped += 1;
            return true;
        }
        let full = s.items.len() >= self.capacity;
        if full {
            s.items.pop_front();
            s.dropped += 1;
        }
        s.items.push_back(item);
        drop(s);
        self.ready.notify_one();
        full
    }

    /// The oldest waiting item, waiting up to `timeout` for one.
    pub fn pop(&self, timeout: Duration) -> Pop<T> {
        let mut s = self.lock();
        loop {
            if let Some(item) = s.items.pop_front() {
                return Pop::Item(item);
            }
            if s.closed {
                return Pop::Closed;
            }
            let (next, result) = self
                .ready
                .wait_timeout(s, timeout)
                .unwrap_or_else(|e| e.into_inner());
            s = next;
            if result.timed_out() && s.items.is_empty() {
                return if s.closed { Pop::Closed } else { Pop::Timeout };
            }
        }
    }

    /// Closes the queue: what waits is still popped, then [`Pop::Closed`].
    pub fn close(&self) {
        self.lock().closed = true;
        self.ready.notify_all();
    }

    /// Items dropped so far.
    pub fn dropped(&self) -> u64 {
        self.lock().dropped
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn a_full_queue_drops_its_oldest_and_counts_it() {
        let q = DropOldest::new(2);
        assert!(!q.push(1));
        assert!(!q.push(2));
        assert!(q.push(3));
        assert!(q.push(4));
        assert_eq!(q.dropped(), 2);
        let t = Duration::from_millis(1);
        assert_eq!(q.pop(t), Pop::Item(3));
        assert_eq!(q.pop(t), Pop::Item(4));
        assert_eq!(q.pop(t), Pop::Timeout);
        q.push(5);
        q.close();
        assert_eq!(q.pop(t), Pop::Item(5));
        assert_eq!(q.pop(t), Pop::Closed);
        assert!(q.push(6));
        assert_eq!(q.dropped(), 3);
    }

    #[test]
    fn a_reader_never_waits_for_a_slow_consumer() {
        let q = Arc::new(DropOldest::new(3));
        let producer = {
            let q = Arc::clone(&q);
            std::thread::spawn(move || {
                for i in 0..10_000 {
                    q.push(i);
                }
                q.close();
            })
        };
        let mut seen = Vec::new();
        loop {
            match q.pop(Duration::from_millis(50)) {
                Pop::Item(i) => {
                    seen.push(i);
                    std::thread::sleep(Duration::from_micros(200));
                }
                Pop::Timeout => {}
                Pop::Closed => break,
            }
        }
        producer.join().unwrap();
        // In order, the last always delivered, and every item delivered or dropped.
        assert!(seen.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(seen.last(), Some(&9_999));
        assert_eq!(seen.len() as u64 + q.dropped(), 10_000);
    }
}
