//! N-trailer runs from Python (`ttwr.ntrailer`): the built-in names and one run with an optional
//! MCAP log, its summary back as JSON. The runs themselves are `ttwr_sim::ntrailer::run`.

use pyo3::prelude::*;
use ttwr_sim::Mode;
use ttwr_sim::log::LogCompression;
use ttwr_sim::ntrailer::ChainMcapSink;
use ttwr_sim::ntrailer::{NullChainSink, run_chain};
use ttwr_sim::scenario::{ChainLawKind, builtins};

use crate::convert::err;
use crate::runs::interruptible_one;

/// Names of the built-in N-trailer scenarios (see `ttwr.ntrailer`).
#[pyfunction]
pub(crate) fn ntrailer_builtin_names() -> Vec<&'static str> {
    builtins::NTRAILER_NAMES.to_vec()
}

/// Runs a built-in N-trailer scenario (`mode`: continuous or sampled) with its own law or
/// `controller` (`chain-cascade`, `chain-lq`), writing its MCAP log to `mcap` when given;
/// returns the summary as JSON.
#[pyfunction]
#[pyo3(signature = (name, mode = "continuous", mcap = None, controller = None))]
pub(crate) fn run_ntrailer(
    py: Python<'_>,
    name: &str,
    mode: &str,
    mcap: Option<String>,
    controller: Option<&str>,
) -> PyResult<String> {
    let mut scenario = builtins::ntrailer_builtin(name).map_err(err)?;
    if let Some(c) = controller {
        scenario.controller = ChainLawKind::parse(c).map_err(|e| err(format!("invalid controller {e}")))?;
    }
    let mode: Mode = mode.parse().map_err(err)?;
    let summary = interruptible_one(py, || match &mcap {
        Some(path) => {
            let path = std::path::Path::new(path);
            let mut sink = ChainMcapSink::create(path, &scenario, LogCompression::default())?;
            run_chain(&scenario, mode, &mut sink)
        }
        None => run_chain(&scenario, mode, &mut NullChainSink),
    })?
    .map_err(err)?;
    serde_json::to_string(&summary).map_err(err)
}
