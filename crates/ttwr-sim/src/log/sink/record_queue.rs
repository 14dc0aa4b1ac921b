//! A bounded single-producer, single-consumer queue of fixed-size records, moved in batches so
//! that the producer pays one hand-over per batch, not per record. The producer blocks when
//! `slots` batches wait for the consumer (back-pressure): at most `slots + 2` batches of
//! `batch_len` records exist at once (queued, being filled, being consumed), whatever the speed
//! of the consumer. Emptied batches go back to the producer, so a steady run allocates nothing.
//!
//! A batch's records are slots that stay allocated and initialized from one use to the next:
//! the producer fills a slot in place ([`Producer::push_with`]) and the consumer reads it in
//! place ([`Batch::iter_mut`]), so a record is written once and read once, never built
//! elsewhere and moved in or out.
//!
//! **No wake-up per batch.** Handing a batch to a consumer asleep in a channel costs the
//! producer a system call that wakes the other core (`futex`, and in a virtual machine an
//! interrupt between virtual CPUs): on the 2-core machine that was 2.3 ms of the simulation
//! thread's 50 s paper-ideal run (195 batches), against ~0.1 ms with a consumer that never
//! sleeps and 1.3–1.5 ms for writing the records themselves (temporary programs timing the
//! simulation thread's CPU time, not kept). So an idle consumer sleeps at most [`POLL`] and
//! looks again, and the producer wakes it only when the queue is full; a blocked producer is
//! woken only once half the slots are free again. The cost is a consumer that wakes every
//! [`POLL`] while the producer has nothing for it (less often while nothing comes: each empty
//! look doubles its sleep up to [`POLL_MAX`]), and a delay of at most [`POLL_MAX`] before it sees
//! a batch, within the room of the queue.

use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

/// How long an idle consumer first sleeps before it looks for batches again: less than the
/// time a producer takes to fill the slots (a 1 ms-step simulation fills a 256-record batch in
/// about 0.13 ms of its time), so that a steady producer rarely finds the queue full.
pub(crate) const POLL: Duration = Duration::from_micros(200);

/// The longest sleep of an idle consumer: each look that finds nothing doubles the sleep up to
/// this, so that a slow producer (a trajectory called back in Python) is not polled thousands
/// of times a second; a producer that fills the queue meanwhile wakes the consumer itself.
pub(crate) const POLL_MAX: Duration = Duration::from_millis(20);

/// The consumer is gone (it stopped, failed or panicked).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Disconnected;

/// Up to `batch_len` records: the first `filled` slots are this batch's, in order; the others
/// hold whatever an earlier use left there.
pub(crate) struct Batch<T> {
    slots: Vec<T>,
    filled: usize,
}

impl<T: Default> Batch<T> {
    fn new(batch_len: usize) -> Self {
        Self { slots: (0..batch_len).map(|_| T::default()).collect(), filled: 0 }
    }
}

impl<T> Batch<T> {
    /// This batch's records, in the order they were pushed.
    pub(crate) fn iter_mut(&mut self) -> impl Iterator<Item = &mut T> {
        self.slots.iter_mut().take(self.filled)
    }
}

/// What both ends share, under one lock.
struct State<T> {
    /// Batches handed over, oldest first.
    full: VecDeque<Batch<T>>,
    /// Read batches, for the producer to reuse.
    empty: Vec<Batch<T>>,
    producer_gone: bool,
    consumer_gone: bool,
    /// The producer waits for room: the consumer wakes it once half the slots are free.
    producer_waiting: bool,
    /// The consumer sleeps for batches: the producer wakes it only when the queue is full.
    consumer_waiting: bool,
}

struct Shared<T> {
    state: Mutex<State<T>>,
    /// Where the consumer sleeps.
    batches: Condvar,
    /// Where the producer waits for room.
    room: Condvar,
    slots: usize,
}

impl<T> Shared<T> {
    /// The state; a panic of the other end while it held the lock leaves the state whole (every
    /// change under the lock is a single push, pop or flag), so the poison is ignored.
    fn lock(&self) -> MutexGuard<'_, State<T>> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// The producing end. Dropping it drops a part-filled batch: [`Producer::flush`] first.
pub(crate) struct Producer<T> {
    batch: Batch<T>,
    batch_len: usize,
    shared: Arc<Shared<T>>,
}

/// The consuming end.
pub(crate) struct Consumer<T> {
    shared: Arc<Shared<T>>,
}

/// A queue of at most `slots` waiting batches of `batch_len` records (both at least 1).
pub(crate) fn bounded<T: Default>(slots: usize, batch_len: usize) -> (Producer<T>, Consumer<T>) {
    let batch_len = batch_len.max(1);
    let slots = slots.max(1);
    let shared = Arc::new(Shared {
        state: Mutex::new(State {
            full: VecDeque::with_capacity(slots),
            empty: Vec::with_capacity(slots + 1),
            producer_gone: false,
            consumer_gone: false,
            producer_waiting: false,
            consumer_waiting: false,
        }),
        batches: Condvar::new(),
        room: Condvar::new(),
        slots,
    });
    let producer = Producer { batch: Batch::new(batch_len), batch_len, shared: Arc::clone(&shared) };
    (producer, Consumer { shared })
}

impl<T: Default> Producer<T> {
    /// Appends a record: `fill` writes it into the next slot, which holds an earlier record or
    /// `T::default()`. Hands the batch over when it is full (blocking while the queue is full).
    ///
    /// # Errors
    /// [`Disconnected`] when the consumer is gone; the record is lost with it.
    pub(crate) fn push_with(&mut self, fill: impl FnOnce(&mut T)) -> Result<(), Disconnected> {
        // A batch is handed over as soon as its last slot is filled, so a slot is always free.
        if let Some(slot) = self.batch.slots.get_mut(self.batch.filled) {
            fill(slot);
            self.batch.filled += 1;
        }
        if self.batch.filled >= self.batch.slots.len() { self.flush() } else { Ok(()) }
    }

    /// Hands over the records gathered so far (nothing when there are none).
    ///
    /// # Errors
    /// As [`Producer::push_with`].
    pub(crate) fn flush(&mut self) -> Result<(), Disconnected> {
        if self.batch.filled == 0 {
            return Ok(());
        }
        let shared = &*self.shared;
        let mut state = shared.lock();
        while state.full.len() >= shared.slots && !state.consumer_gone {
            // Full: the consumer may be asleep for up to POLL; wake it, then wait for room.
            if state.consumer_waiting {
                shared.batches.notify_one();
            }
            state.producer_waiting = true;
            state = shared.room.wait(state).unwrap_or_else(PoisonError::into_inner);
        }
        state.producer_waiting = false;
        if state.consumer_gone {
            // Nobody will read them: the records are lost with the consumer.
            self.batch.filled = 0;
            return Err(Disconnected);
        }
        let next = state.empty.pop();
        let batch = std::mem::replace(
            &mut self.batch,
            next.unwrap_or_else(|| Batch { slots: Vec::new(), filled: 0 }),
        );
        state.full.push_back(batch);
        drop(state);
        if self.batch.slots.is_empty() {
            // No read batch to reuse yet: a new one, made outside the lock.
            self.batch = Batch::new(self.batch_len);
        }
        Ok(())
    }
}

impl<T> Drop for Producer<T> {
    fn drop(&mut self) {
        let mut state = self.shared.lock();
        state.producer_gone = true;
        if state.consumer_waiting {
            self.shared.batches.notify_one();
        }
    }
}

impl<T> Consumer<T> {
    /// The next batch, waiting for it; `None` once the producer is gone and the queue is empty.
    pub(crate) fn recv(&self) -> Option<Batch<T>> {
        let shared = &*self.shared;
        let mut state = shared.lock();
        let mut sleep = POLL;
        loop {
            if let Some(batch) = state.full.pop_front() {
                state.consumer_waiting = false;
                return Some(batch);
            }
            if state.producer_gone {
                return None;
            }
            state.consumer_waiting = true;
            state = shared.batches.wait_timeout(state, sleep).unwrap_or_else(PoisonError::into_inner).0;
            sleep = (sleep * 2).min(POLL_MAX);
        }
    }

    /// Gives a read batch back to the producer for reuse (its slots keep their records, to be
    /// overwritten).
    pub(crate) fn recycle(&self, mut batch: Batch<T>) {
        batch.filled = 0;
        let shared = &*self.shared;
        let mut state = shared.lock();
        // More read batches than the producer can hold at once are freed (after the lock).
        let surplus = if state.empty.len() <= shared.slots {
            state.empty.push(batch);
            None
        } else {
            Some(batch)
        };
        if state.producer_waiting && state.full.len() <= shared.slots / 2 {
            shared.room.notify_one();
        }
        drop(state);
        drop(surplus);
    }
}

impl<T> Drop for Consumer<T> {
    fn drop(&mut self) {
        let mut state = self.shared.lock();
        state.consumer_gone = true;
        if state.producer_waiting {
            self.shared.room.notify_one();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Duration;

    /// A consumer that does not read for a while (a slow writer) stops the producer once
    /// `slots` batches wait and one more is full: what it holds stays bounded.
    #[test]
    fn a_slow_consumer_blocks_the_producer_at_the_capacity() {
        // 10,003 records: the last batch is partly filled, in a recycled batch whose later slots still
        // hold records of an earlier use, which must not be read again.
        let (slots, batch_len, total) = (3, 8, 10_003);
        let (mut producer, consumer) = bounded::<usize>(slots, batch_len);
        let pushed = Arc::new(AtomicUsize::new(0));
        let counter = Arc::clone(&pushed);
        let handle = std::thread::spawn(move || {
            for i in 0..total {
                producer.push_with(|slot| *slot = i)?;
                counter.fetch_add(1, Ordering::SeqCst);
            }
            producer.flush()
        });
        std::thread::sleep(Duration::from_millis(300));
        // `slots` batches queued, and the push that filled the next one blocks in its send.
        let held = (slots + 1) * batch_len - 1;
        assert_eq!(pushed.load(Ordering::SeqCst), held, "the producer must block at the capacity");
        std::thread::sleep(Duration::from_millis(100));
        assert_eq!(pushed.load(Ordering::SeqCst), held, "and stay blocked while nobody reads");
        let mut seen = Vec::with_capacity(total);
        while let Some(mut batch) = consumer.recv() {
            let records: Vec<usize> = batch.iter_mut().map(|r| *r).collect();
            assert!(!records.is_empty() && records.len() <= batch_len);
            seen.extend_from_slice(&records);
            consumer.recycle(batch);
        }
        assert_eq!(handle.join().ok(), Some(Ok(())));
        assert_eq!(seen, (0..total).collect::<Vec<_>>(), "every record, in order");
    }

    /// A batch handed over while the consumer sleeps, the queue far from full and the producer
    /// still there: nothing wakes the consumer, and it still takes the batch (it looks again
    /// every POLL), in order and only what was pushed.
    #[test]
    fn a_sleeping_consumer_finds_a_batch_without_being_woken() {
        let (mut producer, consumer) = bounded::<u32>(4, 3);
        let (tx, rx) = std::sync::mpsc::channel();
        let reader = std::thread::spawn(move || {
            for _ in 0..2 {
                let got = consumer.recv().map(|mut b| b.iter_mut().map(|r| *r).collect::<Vec<_>>());
                if tx.send(got).is_err() {
                    return;
                }
            }
        });
        // Let the consumer fall asleep first.
        std::thread::sleep(Duration::from_millis(50));
        for i in 0..3 {
            producer.push_with(|slot| *slot = i).unwrap();
        }
        let first = rx.recv_timeout(Duration::from_secs(10));
        assert_eq!(first, Ok(Some(vec![0, 1, 2])), "the full batch, found by looking again");
        producer.push_with(|slot| *slot = 7).unwrap();
        producer.flush().unwrap();
        assert_eq!(rx.recv_timeout(Duration::from_secs(10)), Ok(Some(vec![7])), "a flushed part batch");
        drop(producer);
        reader.join().unwrap();
    }

    #[test]
    fn a_gone_consumer_is_an_error_not_a_hang() {
        let (mut producer, consumer) = bounded::<u8>(1, 2);
        drop(consumer);
        assert_eq!(producer.push_with(|slot| *slot = 1), Ok(()));
        assert_eq!(producer.push_with(|slot| *slot = 2), Err(Disconnected));
        assert_eq!(producer.flush(), Ok(()), "nothing left to hand over");
    }
}
