//! Python bindings of ttwr: thin adapters from Python types to `ttwr-core` and `ttwr-sim`. No
//! numerics live here. Scenarios cross the boundary as JSON (the serde form of
//! `ttwr_sim::Scenario`); results come back as numpy arrays that own the simulator's buffers.

use std::sync::Mutex;

use nalgebra::{Matrix2, Vector2, Vector4};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use ttwr_core::dynamic_control::{ControlOutput, Controller};
use ttwr_core::dynamics::Reduced;
use ttwr_core::flat::{FlatOutput, FlatSample};
use ttwr_core::{Configuration, Velocity};
use ttwr_sim::live::LiveOptions;
use ttwr_sim::log::CONTROL_FIELDS;
use ttwr_sim::record::Recorder;
use ttwr_sim::run::Limits;
use ttwr_sim::run::{Job, parallel_map_polled, run_job_recorded};
use ttwr_sim::scenario::builtins;
use ttwr_sim::scenario::{ControllerSpec, Scenario, TrajectorySpec};
use ttwr_sim::{ControllerChoice, Mode};

mod flat_sample;
mod ntrailer;
mod sweep;

create_exception!(_ttwr, TtwrError, PyValueError, "An error reported by the ttwr Rust core (a ValueError).");

fn err(e: impl std::fmt::Display) -> PyErr {
    TtwrError::new_err(e.to_string())
}

fn parse_scenario(json: &str) -> PyResult<Scenario> {
    let s: Scenario = serde_json::from_str(json).map_err(|e| err(format!("malformed scenario: {e}")))?;
    s.validate().map_err(err)?;
    Ok(s)
}

fn vec2<'py>(py: Python<'py>, v: &Vector2<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

fn vec4<'py>(py: Python<'py>, v: &Vector4<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// A row-major 2-D array from a column-major nalgebra matrix.
fn matrix<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &nalgebra::SMatrix<f64, R, C>,
) -> PyResult<Bound<'py, PyAny>> {
    let rows: Vec<f64> = (0..R).flat_map(|i| (0..C).map(move |j| m[(i, j)])).collect();
    Ok(PyArray1::from_vec(py, rows).reshape([R, C])?.into_any())
}

/// Moves a row-major buffer into a numpy array of shape (rows, width) without copying.
fn columns<'py>(py: Python<'py>, data: Vec<f64>, width: usize) -> PyResult<Bound<'py, PyAny>> {
    if width == 1 {
        return Ok(PyArray1::from_vec(py, data).into_any());
    }
    let rows = data.len() / width;
    Ok(PyArray1::from_vec(py, data).reshape([rows, width])?.into_any())
}

fn recorder_dict<'py>(py: Python<'py>, r: Recorder) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t", columns(py, r.t, 1)?)?;
    d.set_item("q", columns(py, r.q, 4)?)?;
    d.set_item("q_ref", columns(py, r.q_ref, 4)?)?;
    d.set_item("u", columns(py, r.u, 2)?)?;
    d.set_item("u_c", columns(py, r.u_c, 2)?)?;
    d.set_item("tau_cmd", columns(py, r.tau_cmd, 2)?)?;
    d.set_item("tau", columns(py, r.tau, 2)?)?;
    d.set_item("gamma_hat", columns(py, r.gamma_hat, 4)?)?;
    d.set_item("e", columns(py, r.e, 4)?)?;
    Ok(d)
}

/// Names of the built-in scenarios: the paper's case studies, the splines, then the
/// reverse-motion ones (`ttwr_sim::scenario::builtins::names`).
#[pyfunction]
fn builtin_names() -> Vec<&'static str> {
    builtins::names().collect()
}

/// A built-in scenario as JSON.
#[pyfunction]
fn builtin_scenario(name: &str) -> PyResult<String> {
    let s = builtins::builtin(name).map_err(err)?;
    serde_json::to_string(&s).map_err(err)
}

/// Parses and validates a TOML scenario; returns its JSON with every default filled in.
#[pyfunction]
fn scenario_from_toml(text: &str) -> PyResult<String> {
    let s = Scenario::from_toml(text).map_err(err)?;
    serde_json::to_string(&s).map_err(err)
}

/// Validates a JSON scenario (partial documents take defaults); returns the complete JSON.
#[pyfunction]
fn normalize_scenario(json: &str) -> PyResult<String> {
    serde_json::to_string(&parse_scenario(json)?).map_err(err)
}

/// A JSON scenario as TOML.
#[pyfunction]
fn scenario_to_toml(json: &str) -> PyResult<String> {
    parse_scenario(json)?.to_toml().map_err(err)
}

fn job(json: &str, controller: &str, mode: &str, mcap: Option<String>) -> PyResult<Job> {
    Ok(Job::new(
        parse_scenario(json)?,
        controller.parse().map_err(err)?,
        mode.parse().map_err(err)?,
        mcap.map(Into::into),
    ))
}

/// Size limits from the keyword arguments (`None`: the default).
fn limits(max_log_bytes: Option<u64>, max_memory_bytes: Option<u64>) -> Limits {
    let d = Limits::default();
    Limits {
        max_log_bytes: max_log_bytes.unwrap_or(d.max_log_bytes),
        max_memory_bytes: max_memory_bytes.unwrap_or(d.max_memory_bytes),
    }
}

/// Runs one simulation with the GIL released; returns (summary JSON, columns). With `flat`, a
/// Python callable `f(t) -> (x[5], y[5])`, the run tracks it instead of the scenario's
/// trajectory (the GIL is taken back for each of its calls). Every `record_every`-th plant
/// sample is kept; a run whose log or record would exceed `max_log_bytes` (default 2 GiB) or
/// `max_memory_bytes` (default 1 GiB) is refused before it starts. With `live` (`IP:PORT`) the
/// run is also served live to Foxglove while it goes (`ttwr_sim::live`): at `speed` times real
/// time (default 1; `max`: unpaced), after waiting up to `live_wait_s` for a client to
/// subscribe to `/ttwr/control`.
#[pyfunction]
#[pyo3(signature = (scenario_json, controller, mode, mcap=None, flat=None, record_every=1, max_log_bytes=None, max_memory_bytes=None, live=None, speed=None, live_wait_s=0.0))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    scenario_json: &str,
    controller: &str,
    mode: &str,
    mcap: Option<String>,
    flat: Option<Py<PyAny>>,
    record_every: u64,
    max_log_bytes: Option<u64>,
    max_memory_bytes: Option<u64>,
    live: Option<String>,
    speed: Option<String>,
    live_wait_s: f64,
) -> PyResult<(String, Bound<'py, PyDict>)> {
    let live = match live {
        Some(addr) => Some(
            LiveOptions::parse(
                ("live=", &addr),
                ("speed=", speed.as_deref().unwrap_or("1")),
                ("live_wait_s=", live_wait_s),
            )
            .map_err(err)?,
        ),
        None => None,
    };
    let job = Job {
        record_every,
        limits: limits(max_log_bytes, max_memory_bytes),
        live,
        ..job(scenario_json, controller, mode, mcap)?
    };
    let (summary, recorder) = match flat {
        None => {
            let (mut r, interrupted) = interruptible(py, |poll| {
                parallel_map_polled(std::slice::from_ref(&job), Some(1), run_job_recorded, &|| {}, poll)
            });
            if let Some(e) = interrupted {
                return Err(e);
            }
            r.pop().ok_or_else(|| err("no result"))?.map_err(err)?
        }
        Some(f) => {
            let flat = PyFlat { f, error: Mutex::new(None) };
            let sim = ttwr_sim::Simulation::with_flat(&job.scenario, job.controller, job.mode, &flat)
                .map_err(err)?;
            let log = ttwr_sim::run::Log {
                mcap: job.mcap.as_deref(),
                compression: job.compression,
                live: job.live.as_ref(),
            };
            let r =
                py.detach(|| ttwr_sim::run::run_recorded_logged(&sim, log, &job.limits, job.record_every));
            if let Some(e) = flat.take_error() {
                return Err(e);
            }
            r.map_err(err)?
        }
    };
    Ok((serde_json::to_string(&summary).map_err(err)?, recorder_dict(py, recorder)?))
}

/// Runs many simulations on `workers` threads with the GIL released, calling `progress()` (if
/// given) after each. Returns, in input order, (summary JSON, columns) for each run that ran and
/// the error message (a str) for each that could not. `record_every` and the limits as for
/// `simulate`, for every run.
#[pyfunction]
#[pyo3(signature = (runs, workers=None, progress=None, record_every=1, max_log_bytes=None, max_memory_bytes=None))]
fn simulate_many<'py>(
    py: Python<'py>,
    runs: Vec<(String, String, String, Option<String>)>,
    workers: Option<usize>,
    progress: Option<Py<PyAny>>,
    record_every: u64,
    max_log_bytes: Option<u64>,
    max_memory_bytes: Option<u64>,
) -> PyResult<Bound<'py, PyList>> {
    let limits = limits(max_log_bytes, max_memory_bytes);
    let jobs: Vec<Result<Job, String>> = runs
        .into_iter()
        .map(|(s, c, m, p)| {
            job(&s, &c, &m, p).map(|j| Job { record_every, limits, ..j }).map_err(|e| message(py, &e))
        })
        .collect();
    let tick = || progress_tick(progress.as_ref());
    let one = |j: &Result<Job, String>| match j {
        Ok(j) => run_job_recorded(j).map_err(|e| e.to_string()),
        Err(e) => Err(e.clone()),
    };
    let (results, interrupted) =
        interruptible(py, |poll| parallel_map_polled(&jobs, workers, one, &tick, poll));
    if let Some(e) = interrupted {
        return Err(e);
    }
    let out = PyList::empty(py);
    for r in results {
        match r {
            Ok((summary, recorder)) => {
                out.append((serde_json::to_string(&summary).map_err(err)?, recorder_dict(py, recorder)?))?
            }
            Err(e) => out.append(e)?,
        }
    }
    Ok(out)
}

/// Runs `work` with the GIL released, giving it a poll that checks Python's signals: a Ctrl-C
/// (KeyboardInterrupt) stops the runs at their next control loop (their logs finished and
/// marked interrupted, runs not started not run) and is returned to be raised.
fn interruptible<R: Send>(py: Python<'_>, work: impl FnOnce(&dyn Fn()) -> R + Send) -> (R, Option<PyErr>) {
    let pending: Mutex<Option<PyErr>> = Mutex::new(None);
    let poll = || {
        Python::attach(|py| {
            if let Err(e) = py.check_signals() {
                if let Ok(mut slot) = pending.lock() {
                    slot.get_or_insert(e);
                }
                ttwr_sim::interrupt::request(ttwr_sim::interrupt::SIGINT);
            }
        });
    };
    let r = py.detach(|| work(&poll));
    let e = pending.into_inner().unwrap_or_else(|e| e.into_inner());
    if e.is_some() {
        ttwr_sim::interrupt::clear();
    }
    (r, e)
}

/// The message of a Python exception, without its type.
fn message(py: Python<'_>, e: &PyErr) -> String {
    e.value(py).str().map_or_else(|_| e.to_string(), |s| s.to_string())
}

/// A flat output whose samples come from a Python callable `f(t) -> (x[5], y[5])`. A Python
/// error is kept and re-raised after the core call, which meanwhile sees a non-finite sample.
struct PyFlat {
    f: Py<PyAny>,
    error: Mutex<Option<PyErr>>,
}

impl PyFlat {
    fn take_error(&self) -> Option<PyErr> {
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
enum AnyFlat {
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
    fn take_error(&self) -> Option<PyErr> {
        match self {
            AnyFlat::Builtin(_) => None,
            AnyFlat::Python(p) => p.take_error(),
        }
    }
}

fn update(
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

fn reference_dict<'py>(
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
fn evaluate<'py>(
    py: Python<'py>,
    t: f64,
    q: [f64; 4],
    u: [f64; 2],
    gamma_hat: [f64; 4],
    controller_json: &str,
    trajectory_json: Option<&str>,
    flat: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec: ControllerSpec = serde_json::from_str(controller_json)
        .map_err(|e| err(format!("malformed controller settings: {e}")))?;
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
    d.set_item("S", matrix::<4, 2>(py, &red.s)?)?;
    d.set_item("Sdot", matrix::<4, 2>(py, &red.s_dot)?)?;
    // FLDC does not evaluate ‖Ṡ‖ (it uses no regressor); RAFLDC does.
    d.set_item("Sdot_norm", ra.s_dot_norm)?;
    let m2 = |m: &Matrix2<f64>| matrix::<2, 2>(py, m);
    d.set_item("M1bar", m2(&red.m1bar)?)?;
    d.set_item("M2bar", m2(&red.m2bar)?)?;
    d.set_item("Cbar", vec2(py, &red.cbar))?;
    d.set_item("Bbar", m2(&red.bbar)?)?;
    d.set_item("M1dag", m2(&dag.m1dag)?)?;
    d.set_item("M2dag", m2(&dag.m2dag)?)?;
    d.set_item("Cdag", vec2(py, &dag.cdag))?;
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
fn reference<'py>(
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
fn any_flat(
    trajectory_json: Option<&str>,
    flat: Option<Py<PyAny>>,
    controller: &ControllerSpec,
) -> PyResult<AnyFlat> {
    Ok(match (trajectory_json, flat) {
        (_, Some(f)) => AnyFlat::Python(PyFlat { f, error: Mutex::new(None) }),
        (Some(j), None) => {
            let t: TrajectorySpec =
                serde_json::from_str(j).map_err(|e| err(format!("malformed trajectory: {e}")))?;
            AnyFlat::Builtin(t.flat(controller).map_err(err)?)
        }
        (None, None) => AnyFlat::Builtin(TrajectorySpec::default().flat(controller).map_err(err)?),
    })
}

/// Reads a ttwr control log chunk by chunk (`ttwr_sim::log::control_log`): (metadata {name: {key:
/// value}}, columns {field: array}, status) of the `/ttwr/control` channel, one row per logged
/// control loop kept. `columns` (field names of `FIELDS`; default all) are the columns read, in
/// `FIELDS` order; `record_every` = N keeps one logged control loop in N (rows 0, N, 2N, ...).
/// A log without footer (a killed run) gives every complete chunk; `status` says so
/// (`complete`, `truncated`, `problem`, `rows`, `rows_logged`, `messages`, `chunks`,
/// `damaged_chunks`).
#[pyfunction]
#[pyo3(signature = (path, columns=None, record_every=1))]
fn read_control_log<'py>(
    py: Python<'py>,
    path: &str,
    columns: Option<Vec<String>>,
    record_every: u64,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let mut options = ttwr_sim::log::ReadOptions::default();
    if let Some(names) = &columns {
        options = options.with_columns(names).map_err(err)?;
    }
    options = options.with_record_every(record_every).map_err(err)?;
    let log = py
        .detach(|| ttwr_sim::log::read_control_log_with(std::path::Path::new(path), &options))
        .map_err(err)?;
    let md = PyDict::new(py);
    for (name, map) in &log.metadata {
        let inner = PyDict::new(py);
        for (k, v) in map {
            inner.set_item(k, v)?;
        }
        md.set_item(name, inner)?;
    }
    let st = log.status.clone();
    let d = PyDict::new(py);
    // Each column's buffer is moved into its numpy array, not copied (`from_vec` wraps the
    // `Vec`, which numpy frees with the array): the columns are held once, and
    // `ttwr.read_control_log` frees each grouped one as it moves it into its group.
    for (name, col) in log.into_columns() {
        d.set_item(name, PyArray1::from_vec(py, col))?;
    }
    let status = PyDict::new(py);
    status.set_item("complete", st.complete)?;
    status.set_item("truncated", st.truncated())?;
    status.set_item("problem", st.problem.clone())?;
    status.set_item("rows", st.rows)?;
    status.set_item("rows_logged", st.rows_logged)?;
    status.set_item("messages", st.messages)?;
    status.set_item("chunks", st.chunks)?;
    status.set_item("damaged_chunks", st.damaged_chunks)?;
    Ok((md, d, status))
}

/// The built-in values of the Rust side as JSON: `vehicle_params` (`VehicleParams::paper()`,
/// Table I), `scenario` (the `paper-ideal` scenario with every field: q(0) of (69), the
/// paper's path, Table II gains and limits), `controllers` and `modes` (the accepted names).
#[pyfunction]
fn defaults() -> PyResult<String> {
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

/// Rewrites the log at `source` as a finished, valid MCAP file at `out`; returns the number of
/// messages kept.
#[pyfunction]
fn recover_mcap(py: Python<'_>, source: &str, out: &str) -> PyResult<u64> {
    let r =
        py.detach(|| ttwr_sim::log::recover_file(std::path::Path::new(source), std::path::Path::new(out)));
    Ok(r.map_err(err)?.messages)
}

/// A plant stepped by hand with a sampled controller fed by your own measurements.
#[pyclass(name = "Stepper", module = "ttwr._ttwr")]
struct PyStepper {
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
struct PyStateEstimator {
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

/// Calls a Python progress callback (if any) after one run; its errors are reported as
/// unraisable (a progress bar must never stop the runs).
pub(crate) fn progress_tick(progress: Option<&Py<PyAny>>) {
    if let Some(cb) = progress {
        Python::attach(|py| {
            if let Err(e) = cb.call0(py) {
                e.write_unraisable(py, None);
            }
        });
    }
}

/// The native module `ttwr._ttwr`.
#[pymodule]
fn _ttwr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("TtwrError", m.py().get_type::<TtwrError>())?;
    m.add("FIELDS", CONTROL_FIELDS.to_vec())?;
    m.add("LIVE_DEFAULT_ADDR", ttwr_sim::live::DEFAULT_ADDR)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(builtin_names, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(normalize_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_many, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(read_control_log, m)?)?;
    m.add_function(wrap_pyfunction!(defaults, m)?)?;
    m.add_function(wrap_pyfunction!(recover_mcap, m)?)?;
    m.add_function(wrap_pyfunction!(reference, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::run_summaries, m)?)?;
    m.add_function(wrap_pyfunction!(flat_sample::sample_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(ntrailer::ntrailer_builtin_names, m)?)?;
    m.add_function(wrap_pyfunction!(ntrailer::run_ntrailer, m)?)?;
    m.add_class::<PyStepper>()?;
    m.add_class::<PyStateEstimator>()?;
    Ok(())
}
