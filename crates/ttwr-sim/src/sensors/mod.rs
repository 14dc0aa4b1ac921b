//! Sensor models of the simulator (docs/estimator.md, §7): an overhead camera (rate, latency
//! and its jitter, noise, lost frames) and wheel encoders (whole counts), configured by the
//! scenario's `[sensors]` table ([`crate::scenario::SensorsSpec`]); through them the controller sees only what the core's state
//! estimator makes of the measurements.

mod camera;
mod encoders;
mod metrics;
mod rng;
mod sensing;

pub use camera::CameraModel;
pub use encoders::EncoderModel;
pub use metrics::{EstimatorMetrics, EstimatorSummary};
pub use rng::SplitMix64;
pub use sensing::{HISTORY, SensorLoop, check_reachable, estimator_config};
