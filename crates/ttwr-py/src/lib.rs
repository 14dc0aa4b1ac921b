//! Python bindings of ttwr: thin adapters from Python types to `ttwr-core` and `ttwr-sim`. No
//! numerics live here. Scenarios cross the boundary as JSON (the serde form of
//! `ttwr_sim::Scenario`); results come back as numpy arrays that own the simulator's buffers.

use pyo3::prelude::*;
use ttwr_sim::log::CONTROL_FIELDS;

mod convert;
mod evaluate;
mod flat_sample;
mod ntrailer;
mod plan;
mod rollout;
mod runs;
mod scenarios;
mod stepper;
mod sweep;

use crate::convert::TtwrError;
use crate::stepper::{PyStateEstimator, PyStepper};

/// The native module `ttwr._ttwr`.
#[pymodule]
fn _ttwr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("TtwrError", m.py().get_type::<TtwrError>())?;
    m.add("FIELDS", CONTROL_FIELDS.to_vec())?;
    m.add("CHAIN_FIELDS", ttwr_sim::ntrailer::CHAIN_FIELDS.to_vec())?;
    m.add("LIVE_DEFAULT_ADDR", ttwr_sim::live::DEFAULT_ADDR)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(scenarios::builtin_names, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::builtin_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::scenario_from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::normalize_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::scenario_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(runs::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(runs::simulate_many, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(runs::read_control_log, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios::defaults, m)?)?;
    m.add_function(wrap_pyfunction!(runs::recover_mcap, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::reference, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::run_summaries, m)?)?;
    m.add_function(wrap_pyfunction!(flat_sample::sample_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(ntrailer::ntrailer_builtin_names, m)?)?;
    m.add_function(wrap_pyfunction!(ntrailer::run_ntrailer, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan_builtin_names, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan_spec, m)?)?;
    m.add_function(wrap_pyfunction!(plan::run_plan, m)?)?;
    m.add_function(wrap_pyfunction!(rollout::hold_rollout, m)?)?;
    m.add_function(wrap_pyfunction!(rollout::kinematic_rollout, m)?)?;
    m.add_class::<PyStepper>()?;
    m.add_class::<PyStateEstimator>()?;
    Ok(())
}
