//! What a run reports while it runs: one record per control loop and one per plant sample,
//! delivered to a [`Sink`] (an MCAP log, an in-memory recorder, or nothing).

pub(crate) mod recorder;
pub(crate) mod summary;

pub use recorder::Recorder;
pub use summary::{MetricsAccumulator, Summary, WindowMetrics};

use crate::error::SimError;

/// One controller evaluation with the plant state it saw (the core's record, in f64).
pub type LoopRecord<'a> = ttwr_core::closed_loop::LoopRecord<'a, f64>;

/// The plant at one sample instant t = step·dt, with the control in force (in f64).
pub type SampleRecord = ttwr_core::closed_loop::SampleRecord<f64>;

/// The estimator at one sample, against the truth (in f64).
pub type EstimateRecord<'a> = ttwr_core::closed_loop::EstimateRecord<'a, f64>;

/// Receives what a run reports. Every method has a no-op default.
pub trait Sink {
    /// Once before the first step.
    ///
    /// # Errors
    /// A sink's own failure (e.g. I/O) stops the run.
    fn begin(&mut self) -> Result<(), SimError> {
        Ok(())
    }
    /// Every controller evaluation that is logged: each plant step in continuous mode, each
    /// sample in sampled mode.
    ///
    /// # Errors
    /// As [`Sink::begin`].
    fn on_loop(&mut self, _record: &LoopRecord<'_>) -> Result<(), SimError> {
        Ok(())
    }
    /// Every plant sample (each dt).
    ///
    /// # Errors
    /// As [`Sink::begin`].
    fn on_sample(&mut self, _record: &SampleRecord) -> Result<(), SimError> {
        Ok(())
    }
    /// Every sample of a run through sensors: the estimate against the truth.
    ///
    /// # Errors
    /// As [`Sink::begin`].
    fn on_estimate(&mut self, _record: &EstimateRecord<'_>) -> Result<(), SimError> {
        Ok(())
    }
    /// Once at the end, also when the run failed.
    ///
    /// # Errors
    /// As [`Sink::begin`].
    fn end(&mut self, _summary: &Summary) -> Result<(), SimError> {
        Ok(())
    }
}

/// A sink that keeps nothing (benchmarks, metrics only).
#[derive(Debug, Default, Clone, Copy)]
pub struct NullSink;

impl Sink for NullSink {}

impl<A: Sink, B: Sink> Sink for (A, B) {
    fn begin(&mut self) -> Result<(), SimError> {
        self.0.begin()?;
        self.1.begin()
    }
    fn on_loop(&mut self, r: &LoopRecord<'_>) -> Result<(), SimError> {
        self.0.on_loop(r)?;
        self.1.on_loop(r)
    }
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        self.0.on_sample(r)?;
        self.1.on_sample(r)
    }
    fn on_estimate(&mut self, r: &EstimateRecord<'_>) -> Result<(), SimError> {
        self.0.on_estimate(r)?;
        self.1.on_estimate(r)
    }
    fn end(&mut self, s: &Summary) -> Result<(), SimError> {
        self.0.end(s)?;
        self.1.end(s)
    }
}

impl<S: Sink + ?Sized> Sink for &mut S {
    fn begin(&mut self) -> Result<(), SimError> {
        (**self).begin()
    }
    fn on_loop(&mut self, r: &LoopRecord<'_>) -> Result<(), SimError> {
        (**self).on_loop(r)
    }
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        (**self).on_sample(r)
    }
    fn on_estimate(&mut self, r: &EstimateRecord<'_>) -> Result<(), SimError> {
        (**self).on_estimate(r)
    }
    fn end(&mut self, s: &Summary) -> Result<(), SimError> {
        (**self).end(s)
    }
}
