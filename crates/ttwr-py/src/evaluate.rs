//! The controller and the flatness map evaluated once at a given state (`evaluate`,
//! `reference`), on a built-in trajectory or a Python callable.

use nalgebra::{Matrix2, Vector4};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Mutex;
use ttwr_core::dynamic_control::{ControlOutput, Controller};
use ttwr_core::dynamics::Reduced;
use ttwr_core::flat::{FlatOutput, FlatSample};
use ttwr_core::{Configuration, Velocity};
use ttwr_sim::ControllerChoice;
use ttwr_sim::scenario::{ControllerSpec, TrajectorySpec};

use crate::convert::{err, from_json, matrix, vec2, vec4};

/// A flat output whose samples come from a Python callable `f(t) -> (x[5], y[5])`. A Python
/// error is kept and re-raised after the core call, which meanwhile sees a non-finite sample.
pub(crate) struct PyFlat {
    pub(crate) f: Py<PyAny>,
    pub(crate) error: Mutex<Option<PyErr>>,
}

impl PyFlat {
    pub(crate) fn take_error(&self) -> Option<PyErr> {
        self.error.lock().map_or(None, |mut e| e.take())
    }
}

impl FlatOutput<f64> for PyFlat {
    fn sample(&self, t_s: f64) -> FlatSample<f64> {
        let r = Python::attach(|py| -> PyResult<FlatSample<f64>> {
            let (x, y): ([f64; 5], [f64; 5]) = self.f.call1(py, (t_s,))?.extract(py)?;
            Ok(FlatSample { x, y })
        });
        r.unwrap_or_else(|e| {
            if let Ok(mut slot) = self.error.lock() {
                slot.get_or_insert(e);
            }
            FlatSample { x: [f64::NAN; 5], y: [f64::NAN; 5] }
        })
    }
}

/// Either a built-in trajectory or a Python callable.
pub(crate) enum AnyFlat {
    Builtin(ttwr_sim::scenario::ScenarioFlat),
    Python(PyFlat),
}

impl FlatOutput<f64> for AnyFlat {
    fn sample(&self, t_s: f64) -> FlatSample<f64> {
        match self {
            AnyFlat::Builtin(b) => b.sample(t_s),
            AnyFlat::Python(p) => p.sample(t_s),
        }
    }
}

impl AnyFlat {
    pub(crate) fn take_error(&self) -> Option<PyErr> {
        match self {
            AnyFlat::Builtin(_) => None,
            AnyFlat::Python(p) => p.take_error(),
        }
    }
}

pub(crate) fn update(
    spec: &ControllerSpec,
    choice: ControllerChoice,
    flat: &AnyFlat,
    t: f64,
    q: &Configuration<f64>,
    u: &Velocity<f64>,
    g: &Vector4<f64>,
) -> PyResult<ControlOutput<f64>> {
    let c = Controller::new(ttwr_sim::scenario::controller_config(spec, choice), flat).map_err(err)?;
    let out = c.update(t, q, u, g);
    if let Some(e) = flat.take_error() {
        return Err(e);
    }
    out.map_err(err)
}

pub(crate) fn reference_dict<'py>(
    py: Python<'py>,
    r: &ttwr_core::reference::Reference<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in [
        ("xr", r.xr),
        ("yr", r.yr),
        ("th1r", r.th1r),
        ("th0r", r.th0r),
        ("u1r", r.u1r),
        ("omega1r", r.omega1r),
        ("u2r", r.u2r),
        ("du1r", r.du1r),
        ("domega1r", r.domega1r),
        ("du2r", r.du2r),
    ] {
        d.set_item(k, v)?;
    }
    Ok(d)
}

/// Every intermediate quantity of one control step (see the Python `ttwr.evaluate`).
#[pyfunction]
#[pyo3(signature = (t, q, u, gamma_hat, controller_json, trajectory_json=None, flat=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate<'py>(
    py: Python<'py>,
    t: f64,
    q: [f64; 4],
    u: [f64; 2],
    gamma_hat: [f64; 4],
    controller_json: &str,
    trajectory_json: Option<&str>,
    flat: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec: ControllerSpec = from_json(controller_json, "controller setting")?;
    let flat = any_flat(trajectory_json, flat, &spec)?;
    let (q, u, g) = (Configuration::from(q), Velocity::from(u), Vector4::from(gamma_hat));
    let fl = update(&spec, ControllerChoice::Fldc, &flat, t, &q, &u, &g)?;
    let ra = update(&spec, ControllerChoice::Rafldc, &flat, t, &q, &u, &g)?;
    let rs = update(&spec, ControllerChoice::RafldcSat, &flat, t, &q, &u, &g)?;
    let model = ttwr_core::model::Model::new(spec.params).map_err(err)?;
    let red = Reduced::new(&model, &q, &u).map_err(err)?;
    let dag = red.dagger();
    let d = PyDict::new(py);
    d.set_item("ref", reference_dict(py, &fl.reference)?)?;
    d.set_item("s", matrix::<4, 2>(py, &red.s)?)?;
    d.set_item("s_dot", matrix::<4, 2>(py, &red.s_dot)?)?;
    // FLDC does not evaluate ‖Ṡ‖ (it uses no regressor); RAFLDC does.
    d.set_item("s_dot_norm", ra.s_dot_norm)?;
    let m2 = |m: &Matrix2<f64>| matrix::<2, 2>(py, m);
    d.set_item("m1bar", m2(&red.m1bar)?)?;
    d.set_item("m2bar", m2(&red.m2bar)?)?;
    d.set_item("cbar", vec2(py, &red.cbar))?;
    d.set_item("bbar", m2(&red.bbar)?)?;
    d.set_item("m1dag", m2(&dag.m1dag)?)?;
    d.set_item("m2dag", m2(&dag.m2dag)?)?;
    d.set_item("cdag", vec2(py, &dag.cdag))?;
    let k = &fl.kinematic;
    d.set_item("e", vec4(py, &k.e))?;
    d.set_item("z", vec4(py, &k.z))?;
    d.set_item("w", vec2(py, &k.w))?;
    d.set_item("u_c", vec2(py, &k.u_c))?;
    d.set_item("du_c", vec2(py, &k.du_c))?;
    d.set_item("eps", vec2(py, &fl.eps))?;
    d.set_item("tau_fldc", vec2(py, &fl.tau))?;
    d.set_item("tau_rafldc", vec2(py, &ra.tau))?;
    d.set_item("tau_rafldc_sat", vec2(py, &rs.tau))?;
    d.set_item("gamma_dot", vec4(py, &ra.gamma_dot))?;
    d.set_item("rho", ra.rho)?;
    d.set_item("V1", k.v1)?;
    Ok(d)
}

/// The flatness map (7)–(10) at `t` for a trailer length `d_m`: the reference dict of
/// `evaluate`; `direction` is `"forward"` or `"reverse"` (docs/reverse.md).
#[pyfunction]
#[pyo3(signature = (t, d_m, trajectory_json=None, flat=None, min_speed_mps=1e-3, direction="forward"))]
pub(crate) fn reference<'py>(
    py: Python<'py>,
    t: f64,
    d_m: f64,
    trajectory_json: Option<&str>,
    flat: Option<Py<PyAny>>,
    min_speed_mps: f64,
    direction: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let mut controller = ControllerSpec { min_ref_speed_mps: min_speed_mps, ..ControllerSpec::default() };
    controller.params.d1_m = d_m;
    let flat = any_flat(trajectory_json, flat, &controller)?;
    let direction = serde_json::from_value(serde_json::Value::from(direction)).map_err(err)?;
    let cfg = ttwr_core::reference::ReferenceConfig { d_m, min_speed_mps, direction };
    cfg.validate().map_err(err)?;
    let r = ttwr_core::reference::Reference::at(&flat, t, &cfg);
    if let Some(e) = flat.take_error() {
        return Err(e);
    }
    reference_dict(py, &r.map_err(err)?)
}

/// The flat output: a Python callable, or the trajectory table (a spline's unset limits from
/// `controller`).
pub(crate) fn any_flat(
    trajectory_json: Option<&str>,
    flat: Option<Py<PyAny>>,
    controller: &ControllerSpec,
) -> PyResult<AnyFlat> {
    Ok(match (trajectory_json, flat) {
        (_, Some(f)) => AnyFlat::Python(PyFlat { f, error: Mutex::new(None) }),
        (Some(j), None) => {
            let t: TrajectorySpec = from_json(j, "trajectory")?;
            AnyFlat::Builtin(t.flat(controller).map_err(err)?)
        }
        (None, None) => AnyFlat::Builtin(TrajectorySpec::default().flat(controller).map_err(err)?),
    })
}
