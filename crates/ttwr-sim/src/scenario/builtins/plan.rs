//! The built-in parking problems (`ttwr_core::plan::scenarios`, docs/planner.md): parallel
//! parking between two boxes at a kerb and backing into a 90° bay in a row of boxes, for one and
//! two trailers (and three into the bay).

use ttwr_core::plan::scenarios::{bay_90, parallel_parking};

use crate::error::SimError;
use crate::scenario::plan::PlanFile;

/// Every built-in plan, in report order.
pub const PLAN_NAMES: [&str; 5] =
    ["plan-parallel-1", "plan-parallel-2", "plan-bay90-1", "plan-bay90-2", "plan-bay90-3"];

/// A built-in plan by name.
///
/// # Errors
/// [`SimError::UnknownScenario`].
pub fn plan_builtin(name: &str) -> Result<PlanFile, SimError> {
    let problem = match name {
        "plan-parallel-1" => parallel_parking(1),
        "plan-parallel-2" => parallel_parking(2),
        "plan-bay90-1" => bay_90(1),
        "plan-bay90-2" => bay_90(2),
        "plan-bay90-3" => bay_90(3),
        _ => return Err(SimError::UnknownScenario(name.to_owned())),
    };
    Ok(PlanFile::from_problem(name, &problem))
}

/// A built-in plan's name or a path to a plan TOML file.
///
/// # Errors
/// [`SimError::UnknownScenario`] for a name that is neither; the file's read, TOML and
/// validation errors, naming the file.
pub fn resolve_plan(name_or_path: &str) -> Result<PlanFile, SimError> {
    if PLAN_NAMES.contains(&name_or_path) {
        return plan_builtin(name_or_path);
    }
    let path = std::path::Path::new(name_or_path);
    if path.extension().is_some_and(|e| e == "toml") || path.exists() {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::file(path, e))?;
        return PlanFile::from_toml(&text).map_err(|e| SimError::in_file(path, e));
    }
    Err(SimError::UnknownScenario(name_or_path.to_owned()))
}
