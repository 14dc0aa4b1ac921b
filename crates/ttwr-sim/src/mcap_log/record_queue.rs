//! A bounded single-producer, single-consumer queue of fixed-size records, moved in batches so
//! that the producer pays one channel hand-over per batch, not per record. The producer blocks
//! when `slots` batches wait for the consumer (back-pressure): at most `slots + 2` batches of
//! `batch_len` records exist at once (queued, being filled, being consumed), whatever the speed
//! of the consumer. Emptied batches go back to the producer, so a steady run allocates nothing.

use std::sync::mpsc::{Receiver, SyncSender, sync_channel};

/// The consumer is gone (it stopped, failed or panicked).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Disconnected;

/// The producing end.
pub(crate) struct Producer<T> {
    batch: Vec<T>,
    batch_len: usize,
    full: SyncSender<Vec<T>>,
    empty: Receiver<Vec<T>>,
}

/// The consuming end.
pub(crate) struct Consumer<T> {
    full: Receiver<Vec<T>>,
    empty: SyncSender<Vec<T>>,
}

/// A queue of at most `slots` waiting batches of `batch_len` records (both at least 1).
pub(crate) fn bounded<T>(slots: usize, batch_len: usize) -> (Producer<T>, Consumer<T>) {
    let batch_len = batch_len.max(1);
    let (full_tx, full_rx) = sync_channel(slots.max(1));
    let (empty_tx, empty_rx) = sync_channel(slots.max(1) + 1);
    let producer =
        Producer { batch: Vec::with_capacity(batch_len), batch_len, full: full_tx, empty: empty_rx };
    (producer, Consumer { full: full_rx, empty: empty_tx })
}

impl<T> Producer<T> {
    /// Appends `record`, handing the batch over when it is full (and blocking while the queue
    /// is full).
    ///
    /// # Errors
    /// [`Disconnected`] when the consumer is gone; the record is lost with it.
    pub(crate) fn push(&mut self, record: T) -> Result<(), Disconnected> {
        self.batch.push(record);
        if self.batch.len() >= self.batch_len { self.flush() } else { Ok(()) }
    }

    /// Hands over the records gathered so far (nothing when there are none).
    ///
    /// # Errors
    /// As [`Producer::push`].
    pub(crate) fn flush(&mut self) -> Result<(), Disconnected> {
        if self.batch.is_empty() {
            return Ok(());
        }
        let next = self.empty.try_recv().unwrap_or_else(|_| Vec::with_capacity(self.batch_len));
        let batch = std::mem::replace(&mut self.batch, next);
        self.full.send(batch).map_err(|_| Disconnected)
    }
}

impl<T> Consumer<T> {
    /// The next batch, waiting for it; `None` once the producer is gone and the queue is empty.
    pub(crate) fn recv(&self) -> Option<Vec<T>> {
        self.full.recv().ok()
    }

    /// Gives an emptied batch back to the producer for reuse.
    pub(crate) fn recycle(&self, mut batch: Vec<T>) {
        batch.clear();
        // A full return queue, or a producer gone, only means this one is freed instead.
        let _ = self.empty.try_send(batch);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Duration;

    /// A consumer that does not read for a while (a slow writer) stops the producer once
    /// `slots` batches wait and one more is full: what it holds stays bounded.
    #[test]
    fn a_slow_consumer_blocks_the_producer_at_the_capacity() {
        let (slots, batch_len, total) = (3, 8, 10_000);
        let (mut producer, consumer) = bounded::<usize>(slots, batch_len);
        let pushed = Arc::new(AtomicUsize::new(0));
        let counter = Arc::clone(&pushed);
        let handle = std::thread::spawn(move || {
            for i in 0..total {
                producer.push(i)?;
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
        while let Some(batch) = consumer.recv() {
            assert!(batch.len() <= batch_len);
            seen.extend_from_slice(&batch);
            consumer.recycle(batch);
        }
        assert_eq!(handle.join().ok(), Some(Ok(())));
        assert_eq!(seen, (0..total).collect::<Vec<_>>(), "every record, in order");
    }

    #[test]
    fn a_gone_consumer_is_an_error_not_a_hang() {
        let (mut producer, consumer) = bounded::<u8>(1, 2);
        drop(consumer);
        assert_eq!(producer.push(1), Ok(()));
        assert_eq!(producer.push(2), Err(Disconnected));
        assert_eq!(producer.flush(), Ok(()), "nothing left to hand over");
    }
}
