//! Sampling a scenario trajectory from Python (`ttwr.Spline.sample`, plotting, tests): the
//! flat output and its derivatives 0..=4 at many times, built once.

use pyo3::prelude::*;
use ttwr_core::flat::FlatOutput;
use ttwr_sim::scenario::{ControllerSpec, TrajectorySpec};

use crate::convert::{err, from_json};

/// (x, y, knot times) of the `[trajectory]` table `trajectory_json` at the times `t_s`: `x[i]`
/// and `y[i]` hold the value and the first four derivatives at `t_s[i]`; the knot times are a
/// spline's waypoint times (empty for an analytic trajectory). A spline's unset limits come
/// from `controller_json` (the defaults if absent).
#[pyfunction]
#[pyo3(signature = (trajectory_json, t_s, controller_json=None))]
#[allow(clippy::type_complexity)]
pub fn sample_trajectory(
    trajectory_json: &str,
    t_s: Vec<f64>,
    controller_json: Option<&str>,
) -> PyResult<(Vec<[f64; 5]>, Vec<[f64; 5]>, Vec<f64>)> {
    let spec: TrajectorySpec = from_json(trajectory_json, "trajectory")?;
    let controller: ControllerSpec = match controller_json {
        Some(j) => from_json(j, "controller setting")?,
        None => ControllerSpec::default(),
    };
    if let Some(i) = t_s.iter().position(|t| !t.is_finite()) {
        return Err(err(format!("t_s[{i}] must be finite")));
    }
    let flat = spec.flat(&controller).map_err(err)?;
    // `flat()` builds a trajectory's own flat output, never a tabulated one.
    let knots = match &flat {
        ttwr_sim::scenario::ScenarioFlat::Spline(s) => {
            (0..=s.pieces().len()).filter_map(|i| s.knot_time_s(i)).collect()
        }
        ttwr_sim::scenario::ScenarioFlat::Builtin(_) | ttwr_sim::scenario::ScenarioFlat::Tabulated(_) => {
            Vec::new()
        }
    };
    let (xs, ys) = t_s.iter().map(|&t| flat.sample(t)).map(|s| (s.x, s.y)).unzip();
    Ok((xs, ys, knots))
}
