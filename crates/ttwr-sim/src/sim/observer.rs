//! The simulator's observer of a core closed loop: every record goes to the run's [`Sink`], and
//! every sample also into the run's window metrics (and, through sensors, the estimator's).

use ttwr_core::closed_loop::LoopObserver;

use crate::error::SimError;
use crate::record::summary::MetricsAccumulator;
use crate::record::{EstimateRecord, LoopRecord, SampleRecord, Sink};
use crate::sensors::EstimatorMetrics;

/// A sink and the metrics of one run, as a [`LoopObserver`].
pub(crate) struct RunObserver<'a, S> {
    pub(crate) sink: &'a mut S,
    pub(crate) metrics: &'a mut MetricsAccumulator,
    pub(crate) estimator: &'a mut EstimatorMetrics,
}

impl<S: Sink> LoopObserver<f64> for RunObserver<'_, S> {
    type Error = SimError;

    fn on_loop(&mut self, record: &LoopRecord<'_>) -> Result<(), SimError> {
        self.sink.on_loop(record)
    }

    fn on_sample(&mut self, record: &SampleRecord) -> Result<(), SimError> {
        self.metrics.add(record);
        self.sink.on_sample(record)
    }

    fn on_estimate(&mut self, record: &EstimateRecord<'_>) -> Result<(), SimError> {
        self.estimator.add(record);
        self.sink.on_estimate(record)
    }
}
