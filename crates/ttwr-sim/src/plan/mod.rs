//! Parking plans: a plan file's problem planned (`ttwr_core::plan`), checked independently at
//! 1 cm, driven segment by segment by the chain's LQ law through the simulator, with the plan's
//! and the run's MCAP logs (docs/planner.md, "In the simulator").

mod run;
mod scene;
mod schedule;
mod single;

pub use run::{
    Clearance, ClearanceSink, PlanOutcome, PlanRunSummary, PlanSummary, make_plan, plan_and_track,
    tracking_scenario,
};
pub use scene::{PLAN_TOPIC, obstacle_entity, write_plan_log};
pub use single::single_trailer_scenario;
