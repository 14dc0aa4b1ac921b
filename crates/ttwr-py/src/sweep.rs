//! Summary-only batches for sweeps (`ttwr.sweep`): many runs on threads with the GIL released,
//! one `summary.json` entry per run and no per-step recording, so that a batch of thousands of
//! runs costs kilobytes, not gigabytes.

use pyo3::prelude::*;
use serde_json::{Value, json};
use ttwr_sim::run::{Job, parallel_map_polled, run_job_sharing, unfinished_summary};
use ttwr_sim::run::{SharedReference, share_references};

use crate::convert::err;
use crate::runs::{interruptible, job, message};

/// One job of a batch: `{"scenario": {...}, "controller": "...", "mode": "...", "mcap": path?}`.
fn batch_job(py: Python<'_>, v: &Value) -> Result<Job, String> {
    let field = |name: &str| v.get(name).ok_or_else(|| format!("job has no `{name}`"));
    let text = |name: &str| {
        field(name)?.as_str().map(str::to_owned).ok_or_else(|| format!("job field `{name}` must be a string"))
    };
    let scenario = field("scenario")?.to_string();
    let mcap = match v.get("mcap") {
        None | Some(Value::Null) => None,
        Some(_) => Some(text("mcap")?),
    };
    job(&scenario, &text("controller")?, &text("mode")?, mcap).map_err(|e| message(py, &e))
}

/// The entry of a job that could not be set up: not survived, `failure` says why.
fn setup_failure(v: &Value, error: &str) -> Value {
    let name = v.get("scenario").and_then(|s| s.get("name")).cloned().unwrap_or(Value::Null);
    json!({
        "scenario": name,
        "controller": v.get("controller").cloned().unwrap_or(Value::Null),
        "mode": v.get("mode").cloned().unwrap_or(Value::Null),
        "survived": false,
        "t_end": 0.0,
        "failure": format!("error: {error}"),
        "gamma_hat": [0.0, 0.0, 0.0, 0.0],
        "windows": {},
    })
}

/// Runs a batch of jobs (a JSON list, see [`batch_job`]) on `workers` threads (all cores when
/// `None`) with the GIL released, calling `progress()` (if given) after each run. Returns a JSON
/// list with one summary per job, in input order: a job that cannot be set up or run gives an
/// entry whose `failure` says why, and never loses the batch. Ctrl-C stops it (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (jobs_json, workers=None, progress=None))]
pub fn run_summaries(
    py: Python<'_>,
    jobs_json: &str,
    workers: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    let specs: Vec<Value> = serde_json::from_str(jobs_json)
        .map_err(|e| err(format!("jobs_json must be a JSON list of jobs: {e}")))?;
    let jobs: Vec<Result<Job, String>> = specs.iter().map(|v| batch_job(py, v)).collect();
    // The runs of a sweep mostly share their trajectory: each distinct one's reference is
    // evaluated once for the batch (docs/sweep-reference-cache.md).
    let shares = share_references(jobs.iter().map(|j| j.as_ref().ok()));
    let items: Vec<(&Result<Job, String>, Option<SharedReference>)> = jobs.iter().zip(shares).collect();
    let tick = || crate::runs::progress_tick(progress.as_ref());
    let one = |(j, share): &(&Result<Job, String>, Option<SharedReference>)| match j {
        Ok(j) => Ok(run_job_sharing(j, share.as_ref()).unwrap_or_else(|e| unfinished_summary(j, &e))),
        Err(e) => Err(e.clone()),
    };
    let (results, interrupted) =
        interruptible(py, |poll| parallel_map_polled(&items, workers, one, &tick, poll));
    if let Some(e) = interrupted {
        return Err(e);
    }
    let entries: Vec<Value> = results
        .into_iter()
        .zip(&specs)
        .map(|(r, spec)| match r {
            Ok(summary) => {
                serde_json::to_value(&summary).unwrap_or_else(|e| setup_failure(spec, &e.to_string()))
            }
            Err(e) => setup_failure(spec, &e),
        })
        .collect();
    serde_json::to_string(&entries).map_err(err)
}
