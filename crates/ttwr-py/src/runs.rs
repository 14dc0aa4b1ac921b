//! Runs: one scenario simulated (`simulate`), many in parallel (`simulate_many`), with the GIL
//! released and Ctrl-C honoured; logs read back and recovered.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::Mutex;
use ttwr_sim::live::LiveOptions;
use ttwr_sim::run::Limits;
use ttwr_sim::run::{Job, parallel_map_polled, run_job_recorded};

use crate::convert::{err, parse_scenario, recorder_dict};
use crate::evaluate::PyFlat;

pub(crate) fn job(json: &str, controller: &str, mode: &str, mcap: Option<String>) -> PyResult<Job> {
    Ok(Job::new(
        parse_scenario(json)?,
        controller.parse().map_err(err)?,
        mode.parse().map_err(err)?,
        mcap.map(Into::into),
    ))
}

/// Size limits from the keyword arguments (`None`: the default).
pub(crate) fn limits(max_log_bytes: Option<u64>, max_memory_bytes: Option<u64>) -> Limits {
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
pub(crate) fn simulate<'py>(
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
        None => interruptible_one(py, || run_job_recorded(&job))?.map_err(err)?,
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
pub(crate) fn simulate_many<'py>(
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

/// Runs `work` once on a worker thread with the GIL released while this thread checks Python's
/// signals ([`interruptible`]): a Ctrl-C stops the run at its next record (its log finished and
/// marked interrupted) and is raised as `KeyboardInterrupt`. Every single run of the bindings
/// goes through here: `simulate`, `run_ntrailer`, `run_plan`.
pub(crate) fn interruptible_one<R: Send>(py: Python<'_>, work: impl Fn() -> R + Sync) -> PyResult<R> {
    let (mut r, interrupted) =
        interruptible(py, |poll| parallel_map_polled(&[()], Some(1), |_: &()| work(), &|| {}, poll));
    if let Some(e) = interrupted {
        return Err(e);
    }
    r.pop().ok_or_else(|| err("no result"))
}

/// Runs `work` with the GIL released, giving it a poll that checks Python's signals: a Ctrl-C
/// (KeyboardInterrupt) stops the runs at their next control loop (their logs finished and
/// marked interrupted, runs not started not run) and is returned to be raised.
pub(crate) fn interruptible<R: Send>(
    py: Python<'_>,
    work: impl FnOnce(&dyn Fn()) -> R + Send,
) -> (R, Option<PyErr>) {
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
pub(crate) fn message(py: Python<'_>, e: &PyErr) -> String {
    e.value(py).str().map_or_else(|_| e.to_string(), |s| s.to_string())
}

/// Reads a ttwr log chunk by chunk (`ttwr_sim::log::control_log`): (metadata {name: {key:
/// value}}, columns {field: array}, status) of one flat message, one row per logged message
/// kept: `message` `"control"` (default) reads the `/ttwr/control` loop (`FIELDS`), `"chain"` an
/// N-trailer log's `/ttwr/chain` (`CHAIN_FIELDS`). `columns` (field names of the message;
/// default all) are the columns read, in field order; `record_every` = N keeps one logged
/// message in N (rows 0, N, 2N, ...). A log without footer (a killed run) gives every complete
/// chunk; `status` says so (`complete`, `truncated`, `problem`, `rows`, `rows_logged`,
/// `messages`, `chunks`, `damaged_chunks`).
#[pyfunction]
#[pyo3(signature = (path, columns=None, record_every=1, message="control"))]
pub(crate) fn read_control_log<'py>(
    py: Python<'py>,
    path: &str,
    columns: Option<Vec<String>>,
    record_every: u64,
    message: &str,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let flat = match message {
        "control" => ttwr_sim::log::CONTROL_MESSAGE,
        "chain" => ttwr_sim::ntrailer::CHAIN_MESSAGE,
        other => return Err(err(format!("invalid message `{other}`: expected control or chain"))),
    };
    let mut options = ttwr_sim::log::ReadOptions::of(flat);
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

/// Rewrites the log at `source` as a finished, valid MCAP file at `out`; returns the number of
/// messages kept.
#[pyfunction]
pub(crate) fn recover_mcap(py: Python<'_>, source: &str, out: &str) -> PyResult<u64> {
    let r =
        py.detach(|| ttwr_sim::log::recover_file(std::path::Path::new(source), std::path::Path::new(out)));
    Ok(r.map_err(err)?.messages)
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
