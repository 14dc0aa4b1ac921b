//! The MCAP log written off the simulation's thread: the simulation copies each loop's field
//! values and each plant sample into a fixed-size record and hands it to a writer thread through
//! a bounded queue; the writer thread runs the same [`McapSink`] code (protobuf and JSON
//! encoding, chunk compression, file I/O), so the file is byte for byte the one the
//! single-threaded sink writes with the same settings.

use std::io::{Seek, Write};
use std::path::Path;
use std::thread::JoinHandle;

use nalgebra::Vector4;
use ttwr_core::flat::FlatOutput;

use super::record_queue::{self, Consumer, Producer};
use super::{EstimateValues, LogCompression, McapSink, estimate_values};
use crate::error::SimError;
use crate::log::control_message::{self, CONTROL_FIELDS, control_values};
use crate::record::summary::Summary;
use crate::record::{EstimateRecord, LoopRecord, SampleRecord, Sink};
use crate::sim::Simulation;

/// Records per batch: one hand-over per ~256 records keeps the channel's cost per record small.
const BATCH_LEN: usize = 256;
/// Batches that may wait for the writer before the simulation blocks: with [`BATCH_LEN`] and
/// ~600-byte records, at most ~1 MiB of queued records ((`QUEUE_SLOTS` + 2) batches) per run.
const QUEUE_SLOTS: usize = 4;

/// What the simulation thread hands to the writer: fixed-size records, no borrows.
// Every record is as large as a loop's: boxing the large variant would allocate per loop, and
// the queue's slots are reused in place, so the size costs memory once, not time.
#[allow(clippy::large_enum_variant)]
enum Message {
    /// A control loop: its step and its message's field values.
    Loop { step: u64, values: [f64; CONTROL_FIELDS.len()] },
    /// A plant sample that the sink draws.
    Sample(SampleRecord),
    /// The estimator at a control instant (a run through sensors).
    Estimate { step: u64, t_s: f64, values: EstimateValues },
    /// The time and γ̂ of the latest plant sample, not drawn: the sink's last state when the
    /// run stops before it draws another.
    Last { t_s: f64, gamma_hat: Vector4<f64> },
    /// A signal stopped the run at `t_s` with this γ̂ (the result metadata says so).
    Interrupted { signal: i32, t_s: f64, gamma_hat: Vector4<f64> },
    /// The run ended with this summary: finish the file as complete.
    End(Box<Summary>),
}

/// What a queue slot holds before its first use: a loop, the record that fills it in place.
impl Default for Message {
    fn default() -> Self {
        Self::Loop { step: 0, values: [0.0; CONTROL_FIELDS.len()] }
    }
}

/// An MCAP log whose encoding, compression and I/O run on a writer thread (see the module
/// documentation). It behaves as [`McapSink`] does: the same file, the same placement of a
/// created file (complete, partial or interrupted), and a writer's failure (I/O error, disk
/// full, even a panic) comes back as the run's error from the next call after it, never lost
/// and never a hang.
pub struct ThreadedMcapSink {
    queue: Option<Producer<Message>>,
    writer: Option<JoinHandle<Result<(), SimError>>>,
    /// The sink's 3D-view stride: only the samples it draws cross the queue.
    viz_every: u64,
    /// Time and γ̂ of the latest sample not sent (not drawn): the sink's last state if the run
    /// stops early. Only these two, not the whole sample: copying a sample at every plant step
    /// cost 4 % of the simulation thread's time in a `perf` profile of a threaded run.
    unsent: Option<(f64, Vector4<f64>)>,
}

impl ThreadedMcapSink {
    /// Creates the file at `path` for `sim` (as [`McapSink::create`]) and starts its writer.
    ///
    /// # Errors
    /// I/O and MCAP errors, naming the file.
    pub fn create<F: FlatOutput<f64> + Clone>(
        path: &Path,
        sim: &Simulation<F>,
        compression: LogCompression,
    ) -> Result<Self, SimError> {
        Self::create_with_tee(path, sim, compression, None)
    }

    /// As [`ThreadedMcapSink::create`], every channel and message also handed to `tee` (on the
    /// writer thread; [`McapSink::create_with_tee`]).
    ///
    /// # Errors
    /// I/O and MCAP errors, naming the file.
    pub fn create_with_tee<F: FlatOutput<f64> + Clone>(
        path: &Path,
        sim: &Simulation<F>,
        compression: LogCompression,
        tee: Option<Box<dyn crate::log::write::MessageTee>>,
    ) -> Result<Self, SimError> {
        let sink: McapSink<super::LogFile> = McapSink::create_with_tee(path, sim, compression, tee)?;
        Self::spawn(sink).map_err(|e| SimError::in_file(path, e))
    }

    /// Moves `sink` (just created, nothing logged yet) onto a new writer thread.
    ///
    /// # Errors
    /// The thread could not be started (the sink is then dropped, which finishes its file as
    /// partial).
    pub fn spawn<W: Write + Seek + Send + 'static>(sink: McapSink<W>) -> Result<Self, SimError> {
        let viz_every = sink.viz_every;
        let (producer, consumer) = record_queue::bounded(QUEUE_SLOTS, BATCH_LEN);
        let writer = std::thread::Builder::new()
            .name("ttwr-mcap-writer".to_owned())
            .spawn(move || serve(sink, &consumer))?;
        Ok(Self { queue: Some(producer), writer: Some(writer), viz_every, unsent: None })
    }

    /// Queues `message`; if the writer is gone, its error.
    fn send(&mut self, message: Message) -> Result<(), SimError> {
        self.send_with(|slot| *slot = message)
    }

    /// Queues the message that `fill` writes into its queue slot; if the writer is gone, its
    /// error.
    fn send_with(&mut self, fill: impl FnOnce(&mut Message)) -> Result<(), SimError> {
        let Some(queue) = self.queue.as_mut() else { return Err(stopped()) };
        match queue.push_with(fill) {
            Ok(()) => Ok(()),
            Err(record_queue::Disconnected) => self.join().and(Err(stopped())),
        }
    }

    /// Hands over the records gathered so far; if the writer is gone, its error.
    fn hand_over(&mut self) -> Result<(), SimError> {
        let Some(queue) = self.queue.as_mut() else { return Err(stopped()) };
        match queue.flush() {
            Ok(()) => Ok(()),
            Err(record_queue::Disconnected) => self.join().and(Err(stopped())),
        }
    }

    /// Hands over what is queued, closes the queue and waits for the writer: its result, a
    /// panic as an error.
    fn join(&mut self) -> Result<(), SimError> {
        let flushed = match self.queue.take() {
            Some(mut queue) => {
                let flushed = queue.flush();
                // Closing the queue is what lets a writer still waiting for records return.
                drop(queue);
                flushed
            }
            None => Ok(()),
        };
        let Some(writer) = self.writer.take() else { return Ok(()) };
        let result = match writer.join() {
            Ok(result) => result,
            Err(payload) => Err(SimError::Io(std::io::Error::other(format!(
                "the log writer thread panicked: {}",
                panic_message(payload.as_ref())
            )))),
        };
        // A writer that ended without an error before taking everything is a bug, not a success.
        result.and(flushed.map_err(|_| stopped()))
    }

    /// Tells the writer that `signal` stopped the run at `t_s`; the run's error (the writer's
    /// own, if it failed first: that is what stopped the log).
    fn interrupt(&mut self, signal: i32, t_s: f64, gamma_hat: Vector4<f64>) -> SimError {
        let sent = self.send(Message::Interrupted { signal, t_s, gamma_hat }).and_then(|()| self.hand_over());
        match sent {
            Ok(()) => SimError::Interrupted { signal, t_s: Some(t_s) },
            Err(e) => e,
        }
    }
}

/// The writer ended before the run did, without an error of its own.
fn stopped() -> SimError {
    SimError::Io(std::io::Error::other("the log writer thread stopped before the run ended"))
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_owned()
    }
}

/// The writer thread: applies the messages in order until the run ends. A failure returns at
/// once; dropping `sink` then finishes its file as partial (or interrupted), as on one thread.
fn serve<W: Write + Seek>(mut sink: McapSink<W>, queue: &Consumer<Message>) -> Result<(), SimError> {
    while let Some(mut batch) = queue.recv() {
        // Read in place: the slots go back to the simulation thread to be written again.
        for message in batch.iter_mut() {
            match message {
                Message::Loop { step, values } => sink.write_loop(*step, values)?,
                Message::Sample(r) => sink.write_sample(r)?,
                Message::Estimate { step, t_s, values } => sink.write_estimate(*step, *t_s, values)?,
                Message::Last { t_s, gamma_hat } => sink.note_sample(*t_s, *gamma_hat),
                Message::Interrupted { signal, t_s, gamma_hat } => {
                    let _ = sink.mark_interrupted(*signal, *t_s, gamma_hat);
                }
                Message::End(summary) => return sink.end(summary),
            }
        }
        queue.recycle(batch);
    }
    // The run stopped early (an error or a signal) and dropped its end of the queue.
    Ok(())
}

impl Sink for ThreadedMcapSink {
    fn on_loop(&mut self, r: &LoopRecord<'_>) -> Result<(), SimError> {
        if let Some(signal) = crate::interrupt::requested() {
            return Err(self.interrupt(signal, r.t_s, r.gamma_hat));
        }
        // Written straight into the slot: a slot last used by a loop (nearly all) is overwritten
        // field by field, any other is replaced.
        self.send_with(|slot| match slot {
            Message::Loop { step, values } => {
                *step = r.step;
                control_message::write_values(r, values);
            }
            other => *other = Message::Loop { step: r.step, values: control_values(r) },
        })
    }

    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        if let Some(signal) = crate::interrupt::requested() {
            return Err(self.interrupt(signal, r.t_s, r.gamma_hat));
        }
        // A sample the sink does not draw only updates its last state: hold it here (half the
        // records cross the queue), and send it if the run stops before a later one is sent.
        if r.step.is_multiple_of(self.viz_every) {
            self.unsent = None;
            self.send(Message::Sample(*r))
        } else {
            self.unsent = Some((r.t_s, r.gamma_hat));
            Ok(())
        }
    }

    fn on_estimate(&mut self, r: &EstimateRecord<'_>) -> Result<(), SimError> {
        self.send(Message::Estimate { step: r.step, t_s: r.t_s, values: estimate_values(r) })
    }

    fn end(&mut self, summary: &Summary) -> Result<(), SimError> {
        self.send(Message::End(Box::new(summary.clone())))?;
        self.join()
    }
}

impl Drop for ThreadedMcapSink {
    fn drop(&mut self) {
        // An early exit (an error elsewhere, a signal) still waits for the writer, which
        // finishes the file as partial or interrupted, from the last sample (as one thread
        // would); errors here have nowhere to go.
        if let Some((t_s, gamma_hat)) = self.unsent.take()
            && self.writer.is_some()
        {
            let _ = self.send(Message::Last { t_s, gamma_hat });
        }
        let _ = self.join();
    }
}
