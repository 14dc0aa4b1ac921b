//! # ttwr-sim
//!
//! The closed-loop simulator of ttwr: the true plant (reduced dynamics in tractor velocities,
//! regular at every hitch angle) integrated with fixed-step RK4, the FLDC/RAFLDC controllers of
//! `ttwr-core` in continuous or sampled mode, disturbances, parameter jumps, torque saturation
//! and an off-axle hitch; the paper's case studies as built-in [`scenario::Scenario`]s; and an
//! MCAP log of every control loop.
//!
//! The rooms, from the bottom up:
//!
//! | module | what it holds |
//! |---|---|
//! | [`error`] | [`SimError`], the one error type of the crate |
//! | [`interrupt`] | SIGINT/SIGTERM recorded, so that runs stop cleanly and say so |
//! | [`scenario`] | configuration: the TOML scenario, its built-ins, the controller, sensor and N-trailer settings, the reference it defines |
//! | [`plant`] | the true plant a scenario builds (the core's scheduled plant in f64) |
//! | [`sensors`] | camera and encoder models, and the core's state estimator behind them |
//! | [`record`] | what a run reports while it runs (sinks of records) and its [`Summary`] |
//! | [`sim`] | one closed-loop run ([`Simulation`]) and the step-by-step [`sim::Stepper`] |
//! | [`log`] | the MCAP log stack: format, writer, reader, recovery, the control message, the file plumbing |
//! | [`live`] | the live view: the log's messages served to Foxglove while the run goes on |
//! | [`run`] | running scenarios to files: jobs in parallel, limits, locks, the shared references of a batch |
//! | [`ntrailer`] | the N-trailer vehicle's runs and logs |
//! | [`plan`] | parking plans: planned, checked, driven by the chain's LQ law, with their logs |
//!
//! Each room imports only the rooms above it in this table (tests/python/test_import_graph.py).
//!
//! The command-line program (`src/bin/ttwr-sim/`, its `cli` module one file per subcommand) is a
//! client of this library and of nothing else.

pub mod error;
pub mod interrupt;
pub mod live;
pub mod log;
pub mod ntrailer;
pub mod plan;
pub mod plant;
pub mod record;
pub mod run;
pub mod scenario;
pub mod sensors;
pub mod sim;

pub use error::SimError;
pub use record::summary::Summary;
pub use scenario::Scenario;
pub use scenario::choice::{ControllerChoice, Mode};
pub use sim::Simulation;
