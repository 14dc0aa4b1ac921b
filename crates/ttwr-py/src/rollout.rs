//! Predictions through the core's models with its one RK4: the plant under a held torque
//! (`hold_rollout`, a latency compensator's prediction) and the kinematic model under a velocity
//! law given as a Python callable (`kinematic_rollout`, test motions).

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use ttwr_core::closed_loop::hold_over;
use ttwr_core::kinematics::{nu_from_u, roll_out_kinematics, u_from_nu};
use ttwr_core::model::Model;
use ttwr_core::params::VehicleParams;
use ttwr_core::plant::{NominalPlant, PlantState};
use ttwr_core::{Configuration, Torque, Velocity};

use crate::convert::{err, from_json};

/// The model of the parameters' JSON (the `[plant]` table's fields, defaults for those absent).
fn model_of(params_json: &str) -> PyResult<Model<f64>> {
    let params: VehicleParams<f64> = from_json(params_json, "vehicle parameters")?;
    Model::new(params).map_err(err)
}

/// The state (q, u) after `duration_s` of the nominal plant of `params_json` under the held
/// torque `tau_nm`, in equal RK4 steps of at most `max_step_s` (`closed_loop::hold_over`; the
/// plant integrates ν, converted from and back to u = J(ψ)·ν).
#[pyfunction]
#[pyo3(signature = (q, u, tau_nm, duration_s, params_json, max_step_s=0.005))]
pub(crate) fn hold_rollout(
    q: [f64; 4],
    u: [f64; 2],
    tau_nm: [f64; 2],
    duration_s: f64,
    params_json: &str,
    max_step_s: f64,
) -> PyResult<([f64; 4], [f64; 2])> {
    let model = model_of(params_json)?;
    let q = Configuration::from(q);
    let nu = nu_from_u(&model, &q, &Velocity::from(u)).map_err(err)?;
    let plant = NominalPlant { model };
    let end = hold_over(&plant, &PlantState { q, nu }, &Torque::from(tau_nm), 0.0, duration_s, max_step_s)
        .map_err(err)?;
    let u_end = u_from_nu(&model, &end.q, &end.nu);
    Ok((end.q.into(), u_end.into()))
}

/// q at t_k = k·h_s, k = 0..=steps (an array (steps + 1, 4)), of q̇ = S(q)·u(t) from `q0` with
/// u(t) = `velocity(t)` → (u1, u2) (`kinematics::roll_out_kinematics`). An exception of
/// `velocity` stops the rollout and is raised as it is.
#[pyfunction]
pub(crate) fn kinematic_rollout<'py>(
    py: Python<'py>,
    q0: [f64; 4],
    velocity: Py<PyAny>,
    h_s: f64,
    steps: u64,
    params_json: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let model = model_of(params_json)?;
    // The first exception of `velocity`; the core sees a NaN velocity and stops there.
    let mut error: Option<PyErr> = None;
    let mut rows: Vec<f64> = q0.to_vec();
    let law = |t: f64| -> Velocity<f64> {
        match velocity.call1(py, (t,)).and_then(|v| v.extract::<[f64; 2]>(py)) {
            Ok(v) => Velocity::from(v),
            Err(e) => {
                error.get_or_insert(e);
                Velocity::new(f64::NAN, f64::NAN)
            }
        }
    };
    let result = roll_out_kinematics(&model, &Configuration::from(q0), (h_s, steps), law, |_, q| {
        rows.extend_from_slice(q.as_slice())
    });
    if let Some(e) = error {
        return Err(e);
    }
    result.map_err(err)?;
    Ok(PyArray1::from_vec(py, rows).reshape([(steps + 1) as usize, 4])?.into_any())
}
