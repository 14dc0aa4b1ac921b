//! # ttwr-sim
//!
//! The closed-loop simulator of ttwr: the true plant (reduced dynamics in tractor velocities,
//! regular at every hitch angle) integrated with fixed-step RK4, the FLDC/RAFLDC controllers of
//! `ttwr-core` in continuous or sampled mode, disturbances, parameter jumps, torque saturation
//! and an off-axle hitch; the paper's case studies as built-in [`scenario::Scenario`]s; and an
//! MCAP log of every control loop.

pub mod atomic;
pub mod builtins;
pub mod builtins_ntrailer;
pub mod builtins_reverse;
pub mod builtins_spline;
pub mod choice;
pub mod control_log;
pub mod control_message;
pub mod error;
pub mod folder_lock;
pub mod interrupt;
pub mod limits;
pub mod live;
pub mod log_reader;
mod mcap_chunk;
pub mod mcap_format;
pub mod mcap_log;
pub mod mcap_read;
mod mcap_source;
pub mod mcap_write;
pub mod name;
pub mod ntrailer_log;
pub mod ntrailer_run;
pub mod plant;
pub mod plausibility;
pub mod prefault;
pub mod read_options;
pub mod record;
pub mod recorder;
pub mod recover;
pub mod runner;
pub mod scenario;
pub mod sensors;
pub mod shared_reference;
pub mod sim;
pub mod stepper;
pub mod summary;
pub mod trajectory;
pub mod writeback;

pub use choice::{ControllerChoice, Mode};
pub use error::SimError;
pub use scenario::Scenario;
pub use sim::Simulation;
pub use summary::Summary;
