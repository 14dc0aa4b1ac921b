//! Scenarios across the boundary: the built-ins, TOML to and from the serde JSON form, and the
//! defaults of every field.

use pyo3::prelude::*;
use ttwr_sim::scenario::Scenario;
use ttwr_sim::scenario::builtins;
use ttwr_sim::{ControllerChoice, Mode};

use crate::convert::{err, parse_scenario};

/// Names of the built-in scenarios: the paper's case studies, the splines, then the
/// reverse-motion ones (`ttwr_sim::scenario::builtins::names`).
#[pyfunction]
pub(crate) fn builtin_names() -> Vec<&'static str> {
    builtins::names().collect()
}

/// A built-in scenario as JSON.
#[pyfunction]
pub(crate) fn builtin_scenario(name: &str) -> PyResult<String> {
    let s = builtins::builtin(name).map_err(err)?;
    serde_json::to_string(&s).map_err(err)
}

/// Parses and validates a TOML scenario; returns its JSON with every default filled in.
#[pyfunction]
pub(crate) fn scenario_from_toml(text: &str) -> PyResult<String> {
    let s = Scenario::from_toml(text).map_err(err)?;
    serde_json::to_string(&s).map_err(err)
}

/// Validates a JSON scenario (partial documents take defaults); returns the complete JSON.
#[pyfunction]
pub(crate) fn normalize_scenario(json: &str) -> PyResult<String> {
    serde_json::to_string(&parse_scenario(json)?).map_err(err)
}

/// A JSON scenario as TOML.
#[pyfunction]
pub(crate) fn scenario_to_toml(json: &str) -> PyResult<String> {
    parse_scenario(json)?.to_toml().map_err(err)
}

/// The built-in values of the Rust side as JSON: `vehicle_params` (`VehicleParams::paper()`,
/// Table I), `scenario` (the `paper-ideal` scenario with every field: q(0) of (69), the
/// paper's path, Table II gains and limits), `controllers` and `modes` (the accepted names).
#[pyfunction]
pub(crate) fn defaults() -> PyResult<String> {
    let scenario = builtins::builtin("paper-ideal").map_err(err)?;
    let controllers: Vec<&str> = ControllerChoice::ALL.iter().map(ControllerChoice::name).collect();
    let modes: Vec<&str> = [Mode::Continuous, Mode::Sampled].iter().map(Mode::name).collect();
    let doc = serde_json::json!({
        "vehicle_params": ttwr_core::params::VehicleParams::<f64>::paper(),
        "scenario": scenario,
        "controllers": controllers,
        "modes": modes,
        "window_metrics": ttwr_sim::record::WindowMetrics::FIELDS,
        "default_controller": ControllerChoice::DEFAULT.name(),
    });
    serde_json::to_string(&doc).map_err(err)
}
