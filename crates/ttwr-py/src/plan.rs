//! Parking plans from Python (`ttwr.plan`): a built-in plan's name, a plan TOML file or a plan as
//! JSON, planned, checked and driven by `ttwr_sim::plan::plan_and_track`; the summary back as
//! JSON.

use pyo3::prelude::*;
use ttwr_sim::Mode;
use ttwr_sim::scenario::PlanFile;
use ttwr_sim::scenario::builtins;

use crate::convert::{err, from_json};
use crate::runs::interruptible_one;

/// Names of the built-in plans.
#[pyfunction]
pub(crate) fn plan_builtin_names() -> Vec<&'static str> {
    builtins::PLAN_NAMES.to_vec()
}

/// A built-in plan (or a plan TOML file) as JSON.
#[pyfunction]
pub(crate) fn plan_spec(name_or_path: &str) -> PyResult<String> {
    let file = builtins::resolve_plan(name_or_path).map_err(err)?;
    serde_json::to_string(&file).map_err(err)
}

/// Plans and drives `spec` (a built-in name, a TOML file's path, or the plan as JSON text),
/// writing `out`/plan.mcap, run.mcap and summary.json; returns the summary as JSON.
#[pyfunction]
#[pyo3(signature = (spec, out, mode = "sampled"))]
pub(crate) fn run_plan(py: Python<'_>, spec: &str, out: &str, mode: &str) -> PyResult<String> {
    let file = if spec.trim_start().starts_with('{') {
        let file: PlanFile = from_json(spec, "plan")?;
        file.validate().map_err(err)?;
        file
    } else {
        builtins::resolve_plan(spec).map_err(err)?
    };
    let mode: Mode = mode.parse().map_err(err)?;
    let dir = std::path::PathBuf::from(out);
    let summary =
        interruptible_one(py, || ttwr_sim::plan::plan_and_track(&file, mode, &dir))?.map_err(err)?;
    serde_json::to_string(&summary).map_err(err)
}
