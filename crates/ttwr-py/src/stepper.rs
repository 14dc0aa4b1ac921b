//! Step-by-step control from Python: `Stepper` (a scenario's plant and controller advanced by
//! the caller, as the camera loop does) and `StateEstimator` (the core's estimator fed by the
//! caller's measurements).

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ttwr_core::{Configuration, Velocity};
use ttwr_sim::ControllerChoice;

use crate::convert::{err, parse_scenario, vec2, vec4};

/// A plant stepped by hand with a sampled controller fed by your own measurements.
#[pyclass(name = "Stepper", module = "ttwr._ttwr")]
pub(crate) struct PyStepper {
    inner: ttwr_sim::sim::Stepper,
}

#[pymethods]
impl PyStepper {
    #[new]
    #[pyo3(signature = (scenario_json, controller=None))]
    fn new(scenario_json: &str, controller: Option<&str>) -> PyResult<Self> {
        let scenario = parse_scenario(scenario_json)?;
        let choice: ControllerChoice =
            controller.map_or(Ok(ControllerChoice::DEFAULT), str::parse).map_err(err)?;
        Ok(Self { inner: ttwr_sim::sim::Stepper::new(&scenario, choice).map_err(err)? })
    }

    /// Plant time [s].
    #[getter]
    fn t(&self) -> f64 {
        self.inner.t()
    }

    /// True configuration q.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec4(py, &self.inner.state().q)
    }

    /// True velocities u.
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec2(py, &self.inner.u())
    }

    /// Current γ̂.
    #[getter]
    fn gamma_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec4(py, self.inner.gamma_hat())
    }

    /// The plant's true parameters (initial set) as JSON.
    #[getter]
    fn params_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner.scenario().plant).map_err(err)
    }

    /// The failure reason, or None.
    #[getter]
    fn failure(&self) -> Option<String> {
        self.inner.failure().map(ToString::to_string)
    }

    /// Evaluates the controller on a measured state and latches its torque. Every key is always
    /// there: on a refusal, `failure` is the reason and the controller's outputs are None. With
    /// `nu`, `disturbance_nm` and `hitch_offset_m` (a state estimator's), `robust` uses them
    /// instead of its own observers.
    #[pyo3(signature = (q, u, nu=None, disturbance_nm=None, hitch_offset_m=None))]
    fn control<'py>(
        &mut self,
        py: Python<'py>,
        q: [f64; 4],
        u: [f64; 2],
        nu: Option<[f64; 2]>,
        disturbance_nm: Option<[f64; 2]>,
        hitch_offset_m: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let measurement = ttwr_core::closed_loop::Measurement {
            q: Configuration::from(q),
            u: Velocity::from(u),
            nu: nu.map(Velocity::from),
            disturbance_nm: disturbance_nm.map(Velocity::from),
            hitch_offset_m,
        };
        let result = self.inner.control_measured(&measurement);
        let (_, applied) = self.inner.torques();
        d.set_item("tau", vec2(py, &applied))?;
        match result {
            Ok(out) => {
                d.set_item("tau_cmd", vec2(py, &out.tau))?;
                d.set_item("u_c", vec2(py, &out.kinematic.u_c))?;
                d.set_item("eps", vec2(py, &out.eps))?;
                d.set_item("e", vec4(py, &out.kinematic.e))?;
                d.set_item("q_ref", vec4(py, &out.reference.q()))?;
                d.set_item("rho", out.rho)?;
                d.set_item("gamma_hat", vec4(py, self.inner.gamma_hat()))?;
                d.set_item("failure", py.None())?;
            }
            Err(reason) => {
                for k in ["tau_cmd", "u_c", "eps", "e", "q_ref", "rho", "gamma_hat"] {
                    d.set_item(k, py.None())?;
                }
                d.set_item("failure", reason.to_string())?;
            }
        }
        Ok(d)
    }

    /// Integrates the plant with the latched torque for `duration_s`.
    fn advance(&mut self, py: Python<'_>, duration_s: f64) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| inner.advance(duration_s)).map_err(err)
    }
}

/// The core's state estimator (docs/estimator.md) for a loop closed in Python: configured by a
/// scenario's `[sensors]` table (the default camera without one) on the controller's nominal
/// model.
#[pyclass(name = "StateEstimator", module = "ttwr._ttwr")]
pub(crate) struct PyStateEstimator {
    inner: Box<ttwr_core::estimator::Estimator<f64, { ttwr_sim::sensors::HISTORY }>>,
    nominal: ttwr_core::model::Model<f64>,
}

#[pymethods]
impl PyStateEstimator {
    #[new]
    fn new(scenario_json: &str) -> PyResult<Self> {
        let scenario = parse_scenario(scenario_json)?;
        let spec = scenario.sensors.clone().unwrap_or_else(|| ttwr_sim::scenario::SensorsSpec {
            camera: ttwr_sim::scenario::CameraSpec::default(),
            encoders: None,
            estimator: None,
        });
        let nominal = ttwr_core::model::Model::new(scenario.controller.params).map_err(err)?;
        let config = ttwr_sim::sensors::estimator_config(&spec, &nominal);
        let inner = ttwr_core::estimator::Estimator::new(config).map_err(err)?;
        Ok(Self { inner: Box::new(inner), nominal })
    }

    /// Fuses a camera pose (x, y, θ1, θ0) exposed at `capture_s`; returns what became of it
    /// (`initialized`, `fused`, `gated`, `too_old`).
    fn fuse_camera(&mut self, capture_s: f64, q: [f64; 4]) -> PyResult<&'static str> {
        let pose = ttwr_core::estimator::CameraPose { capture_s, q: Configuration::from(q) };
        Ok(match self.inner.fuse_camera(&pose).map_err(err)? {
            ttwr_core::estimator::CameraOutcome::Initialized => "initialized",
            ttwr_core::estimator::CameraOutcome::Fused(_) => "fused",
            ttwr_core::estimator::CameraOutcome::Gated(_) => "gated",
            ttwr_core::estimator::CameraOutcome::TooOld => "too_old",
        })
    }

    /// Records the torque applied from `t_s` on.
    fn apply_torque(&mut self, t_s: f64, tau: [f64; 2]) -> PyResult<()> {
        self.inner.apply_torque(t_s, &Velocity::from(tau)).map_err(err)
    }

    /// Records encoder counts (right, left) read at `t_s` (ignored without encoders).
    fn read_encoders(&mut self, t_s: f64, counts: [i64; 2]) -> PyResult<()> {
        self.inner.read_encoders(t_s, counts).map_err(err)
    }

    /// The estimate at `t_s` as a dict (`q`, `u` = J(ψ̂)·ν̂, `nu`, `disturbance_nm`,
    /// `hitch_offset_m`, `hitch_offset_in_use_m`, `std`, `status`), or None before the first
    /// pose.
    fn estimate<'py>(&mut self, py: Python<'py>, t_s: f64) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(e) = self.inner.estimate_at(t_s).map_err(err)? else {
            return Ok(None);
        };
        let u =
            ttwr_core::kinematics::u_from_nu_matrix(&self.nominal, &ttwr_core::kinematics::Trig::new(&e.q))
                * e.nu;
        let d = PyDict::new(py);
        d.set_item("t_s", e.t_s)?;
        d.set_item("q", vec4(py, &e.q))?;
        d.set_item("u", vec2(py, &u))?;
        d.set_item("nu", vec2(py, &e.nu))?;
        d.set_item("disturbance_nm", vec2(py, &e.disturbance_nm))?;
        d.set_item("hitch_offset_m", e.hitch_offset_m)?;
        d.set_item("hitch_offset_in_use_m", e.hitch_offset_in_use_m)?;
        d.set_item("std", PyArray1::from_slice(py, e.std.as_slice()))?;
        let status = match e.status {
            ttwr_core::estimator::EstimatorStatus::Waiting => "waiting",
            ttwr_core::estimator::EstimatorStatus::Tracking => "tracking",
            ttwr_core::estimator::EstimatorStatus::Blind => "blind",
        };
        d.set_item("status", status)?;
        Ok(Some(d))
    }
}
