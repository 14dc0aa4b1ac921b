//! The estimator's history: every torque applied and every encoder reading since the last fused
//! camera frame, in time order, in a fixed-capacity ring (no allocation). A camera frame that
//! arrives late is fused against the state of its capture time, and these events carry the
//! correction to the present again.

use crate::Torque;

/// What happened at an instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventKind<T> {
    /// The torque applied from this instant on [N·m].
    Torque(Torque<T>),
    /// The wheel encoders' counts (right, left) read at this instant.
    Encoders([i64; 2]),
}

/// One event: its time, its sequence number and what happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event<T> {
    /// When \[s\].
    pub t_s: T,
    /// Its sequence number, increasing by one per event.
    pub seq: u64,
    /// What.
    pub kind: EventKind<T>,
}

/// A ring of at most `N` events, oldest first.
#[derive(Debug, Clone, Copy)]
pub struct EventRing<T, const N: usize> {
    slots: [Option<Event<T>>; N],
    head: usize,
    len: usize,
    next_seq: u64,
}

impl<T: Copy, const N: usize> EventRing<T, N> {
    /// An empty ring.
    pub fn new() -> Self {
        Self { slots: [None; N], head: 0, len: 0, next_seq: 0 }
    }

    /// The number of events held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no event is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether the next push needs room first.
    pub fn is_full(&self) -> bool {
        self.len == N
    }

    /// The sequence number the next event will get.
    pub fn next_seq(&self) -> u64 {
        self.next_seq
    }

    /// The `i`-th oldest event.
    pub fn get(&self, i: usize) -> Option<&Event<T>> {
        if i >= self.len {
            return None;
        }
        self.slots[(self.head + i) % N].as_ref()
    }

    /// The newest event.
    pub fn last(&self) -> Option<&Event<T>> {
        self.len.checked_sub(1).and_then(|i| self.get(i))
    }

    /// Appends an event (the caller makes room when [`EventRing::is_full`]); returns its
    /// sequence number, or `None` if the ring is full.
    pub fn push(&mut self, t_s: T, kind: EventKind<T>) -> Option<u64> {
        if N == 0 || self.len == N {
            return None;
        }
        let seq = self.next_seq;
        self.slots[(self.head + self.len) % N] = Some(Event { t_s, seq, kind });
        self.len += 1;
        self.next_seq += 1;
        Some(seq)
    }

    /// Removes and returns the oldest event.
    pub fn pop(&mut self) -> Option<Event<T>> {
        if self.len == 0 {
            return None;
        }
        let e = self.slots[self.head].take();
        self.head = (self.head + 1) % N;
        self.len -= 1;
        e
    }

    /// Removes every event older than sequence number `seq`.
    pub fn drop_before(&mut self, seq: u64) {
        while self.get(0).is_some_and(|e| e.seq < seq) {
            self.pop();
        }
    }
}

impl<T: Copy, const N: usize> Default for EventRing<T, N> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::{EventKind, EventRing};
    use crate::Torque;

    #[test]
    fn events_come_back_oldest_first_with_increasing_sequence_numbers() {
        let mut ring: EventRing<f64, 3> = EventRing::new();
        assert!(ring.is_empty() && ring.last().is_none() && ring.pop().is_none());
        for k in 0..3 {
            assert_eq!(ring.push(f64::from(k), EventKind::Encoders([k.into(), 0])), Some(u64::from(k as u8)));
        }
        assert!(ring.is_full());
        assert_eq!(ring.push(9.0, EventKind::Torque(Torque::zeros())), None, "a full ring refuses");
        assert_eq!(ring.pop().map(|e| e.seq), Some(0));
        assert_eq!(ring.push(3.0, EventKind::Torque(Torque::zeros())), Some(3), "wraps around");
        let seqs: Vec<u64> = (0..ring.len()).filter_map(|i| ring.get(i).map(|e| e.seq)).collect();
        assert_eq!(seqs, [1, 2, 3]);
        assert_eq!(ring.last().map(|e| e.t_s), Some(3.0));
        assert!(ring.get(3).is_none());
        ring.drop_before(3);
        assert_eq!(ring.len(), 1);
        assert_eq!(ring.get(0).map(|e| e.seq), Some(3));
        ring.drop_before(100);
        assert!(ring.is_empty());
        assert_eq!(ring.next_seq(), 4);
    }

    #[test]
    fn a_ring_of_no_capacity_holds_nothing() {
        let mut ring: EventRing<f64, 0> = EventRing::new();
        assert_eq!(ring.push(0.0, EventKind::Torque(Torque::zeros())), None);
        assert!(ring.is_empty());
    }
}
