//! Running scenarios to files: one MCAP log per run, many runs in parallel, and the table and
//! `summary.json` of the `paper` command.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::choice::{ControllerChoice, Mode};
use crate::error::SimError;
use ttwr_core::flat::FlatOutput;

use crate::limits::{self, Limits};
use crate::mcap_log::{LogCompression, McapSink};
use crate::recorder::Recorder;
use crate::scenario::Scenario;
use crate::sim::Simulation;
use crate::summary::{Summary, WindowMetrics};

/// One run to do: a scenario, a controller, a mode, and where its log goes (none: no log).
#[derive(Debug, Clone)]
pub struct Job {
    /// The scenario.
    pub scenario: Scenario,
    /// The controller.
    pub controller: ControllerChoice,
    /// The mode.
    pub mode: Mode,
    /// The MCAP file to write.
    pub mcap: Option<PathBuf>,
    /// Its chunk compression.
    pub compression: LogCompression,
    /// Size limits checked before it starts.
    pub limits: Limits,
    /// Keep every `record_every`-th plant sample in memory ([`run_job_recorded`]; 1: all).
    pub record_every: u64,
}

impl Job {
    /// A job with the default limits, recording every sample.
    pub fn new(scenario: Scenario, controller: ControllerChoice, mode: Mode, mcap: Option<PathBuf>) -> Self {
        Self {
            scenario,
            controller,
            mode,
            mcap,
            compression: LogCompression::default(),
            limits: Limits::default(),
            record_every: 1,
        }
    }
}

/// How a caller of the library raises the log limit (the CLI says its own option).
pub const LOG_LIMIT_OPTION: &str = "the log limit (--max-log-bytes, max_log_bytes=)";
/// How a caller raises the memory limit.
pub const MEMORY_LIMIT_OPTION: &str = "max_memory_bytes=";

/// Runs one job.
///
/// # Errors
/// Invalid scenario, I/O and MCAP errors (a run's own failure is in the summary).
pub fn run_job(job: &Job) -> Result<Summary, SimError> {
    if let Some(signal) = crate::interrupt::requested() {
        return Err(SimError::Interrupted { signal, t_s: None });
    }
    let sim = Simulation::new(&job.scenario, job.controller, job.mode)?;
    match &job.mcap {
        Some(path) => {
            limits::check_log(&job.scenario, job.mode, &job.limits, LOG_LIMIT_OPTION)?;
            let mut sink = McapSink::create(path, &sim, job.compression)?;
            sim.run(&mut sink).map_err(|e| SimError::in_file(path, e))
        }
        None => sim.run(&mut crate::record::NullSink),
    }
}

/// Runs `jobs` on `workers` threads (all cores when `None`), calling `progress` after each;
/// results come back in the order of `jobs`.
pub fn run_jobs(
    jobs: &[Job],
    workers: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Vec<Result<Summary, SimError>> {
    parallel_map(jobs, workers, run_job, progress)
}

/// Runs one job, also recording every plant sample in memory.
///
/// # Errors
/// As [`run_job`].
pub fn run_job_recorded(job: &Job) -> Result<(Summary, Recorder), SimError> {
    let sim = Simulation::new(&job.scenario, job.controller, job.mode)?;
    run_recorded_with(&sim, job.mcap.as_deref(), job.compression, &job.limits, job.record_every)
}

/// Runs `sim` (with any flat output), recording every plant sample in memory and, if `mcap` is
/// given, logging to that file.
///
/// # Errors
/// I/O and MCAP errors.
pub fn run_recorded<F: FlatOutput<f64> + Clone>(
    sim: &Simulation<F>,
    mcap: Option<&Path>,
    compression: LogCompression,
) -> Result<(Summary, Recorder), SimError> {
    run_recorded_with(sim, mcap, compression, &Limits::default(), 1)
}

/// As [`run_recorded`], keeping every `record_every`-th plant sample, after checking the log
/// and the record against `limits`.
///
/// # Errors
/// [`SimError::TooLarge`] before the run starts; I/O and MCAP errors.
pub fn run_recorded_with<F: FlatOutput<f64> + Clone>(
    sim: &Simulation<F>,
    mcap: Option<&Path>,
    compression: LogCompression,
    limits: &Limits,
    record_every: u64,
) -> Result<(Summary, Recorder), SimError> {
    if let Some(signal) = crate::interrupt::requested() {
        return Err(SimError::Interrupted { signal, t_s: None });
    }
    let s = sim.scenario();
    if record_every == 0 {
        return Err(SimError::InvalidArgument {
            option: "record_every".into(),
            reason: "must be at least 1".into(),
        });
    }
    limits::check_memory(s, record_every, limits, MEMORY_LIMIT_OPTION)?;
    if mcap.is_some() {
        limits::check_log(s, sim.mode(), limits, LOG_LIMIT_OPTION)?;
    }
    // Room for the whole run up to ~17 min of 1 ms samples; longer runs grow the buffers (a
    // run that fails early must not have reserved gigabytes).
    let rows = usize::try_from(s.steps() / record_every).unwrap_or(0).saturating_add(1).min(1 << 20);
    let mut recorder = Recorder::with_stride(rows, record_every);
    let summary = match mcap {
        Some(path) => {
            let mut sink = (McapSink::create(path, sim, compression)?, &mut recorder);
            sim.run(&mut sink).map_err(|e| SimError::in_file(path, e))?
        }
        None => sim.run(&mut recorder)?,
    };
    Ok((summary, recorder))
}

/// Maps `f` over `items` on `workers` threads (all cores when `None`), calling `progress` after
/// each item; results come back in the order of `items`.
pub fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    workers: Option<usize>,
    f: impl Fn(&T) -> R + Sync,
    progress: &(dyn Fn() + Sync),
) -> Vec<R> {
    parallel_map_polled(items, workers, f, progress, &|| {})
}

/// As [`parallel_map`], the calling thread meanwhile calling `poll` every 20 ms (an embedding
/// interpreter checks its signals there, and may [`crate::interrupt::request`] a stop).
pub fn parallel_map_polled<T: Sync, R: Send>(
    items: &[T],
    workers: Option<usize>,
    f: impl Fn(&T) -> R + Sync,
    progress: &(dyn Fn() + Sync),
    poll: &dyn Fn(),
) -> Vec<R> {
    let workers = workers
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, items.len().max(1));
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<R>>> = (0..items.len()).map(|_| Mutex::new(None)).collect();
    let (next, slots_ref, f) = (&next, &slots, &f);
    // Each worker holds a sender: the channel disconnects when the last one is done.
    let (tx, rx) = std::sync::mpsc::channel::<()>();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            let tx = tx.clone();
            scope.spawn(move || {
                let _done = tx;
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(i) else { break };
                    let r = f(item);
                    if let Ok(mut slot) = slots_ref[i].lock() {
                        *slot = Some(r);
                    }
                    progress();
                }
            });
        }
        drop(tx);
        while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
            rx.recv_timeout(std::time::Duration::from_millis(20))
        {
            poll();
        }
    });
    // Every index below items.len() was taken by exactly one worker, which filled its slot.
    slots.into_iter().filter_map(|m| m.into_inner().unwrap_or_else(|e| e.into_inner())).collect()
}

/// The `summary.json` entry of a run that did not complete (`error`: why): not survived, its
/// time if it started, the reason in `failure`, γ̂ zero and every window empty.
pub fn unfinished_summary(job: &Job, error: &SimError) -> Summary {
    let t_end = match error {
        SimError::Interrupted { t_s, .. } => t_s.unwrap_or(0.0),
        _ => 0.0,
    };
    Summary {
        scenario: job.scenario.name.clone(),
        controller: job.controller.name().to_owned(),
        mode: job.mode.name().to_owned(),
        survived: false,
        t_end,
        failure: Some(format!("{UNFINISHED}{error}")),
        gamma_hat: [0.0; 4],
        windows: job.scenario.windows.iter().map(|w| (format!("{}-{}", w[0], w[1]), None)).collect(),
    }
}

/// How the `failure` of an [`unfinished_summary`] starts.
pub const UNFINISHED: &str = "unfinished: ";

/// Whether `s` is an [`unfinished_summary`].
pub fn is_unfinished(s: &Summary) -> bool {
    s.failure.as_deref().is_some_and(|f| f.starts_with(UNFINISHED))
}

/// The MCAP file name of a run inside an output folder.
pub fn mcap_path(dir: &Path, scenario: &str, controller: ControllerChoice, mode: Mode) -> PathBuf {
    dir.join(format!("{scenario}__{}__{}.mcap", controller.name(), mode.name()))
}

/// A number with four significant digits (at most three decimals) for everyday magnitudes,
/// with an exponent for huge or tiny ones (a diverged run's torque): never hundreds of digits.
pub fn sig(x: f64) -> String {
    let a = x.abs();
    if !x.is_finite() {
        format!("{x}")
    } else if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{x:.2e}")
    } else {
        let decimals = if a == 0.0 { 3 } else { (3 - a.log10().floor() as i32).clamp(0, 3) as usize };
        format!("{x:.decimals$}")
    }
}

/// A window metric scaled, `-` if the window has none, `*` after it if the run ended before
/// the window's end.
fn cell(w: Option<&WindowMetrics>, v: impl Fn(&WindowMetrics) -> f64, scale: f64) -> String {
    w.map_or_else(|| "-".into(), |w| format!("{}{}", sig(v(w) * scale), if w.complete { "" } else { "*" }))
}

/// A plain-text table of summaries: survival, RMS position error over the whole run and the last
/// window, heading errors, torque use and failures. A value marked * covers only the part of
/// its window before the run ended.
pub fn table(summaries: &[Summary]) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "{:<26} {:<11} {:<10} {:>5} {:>7} {:>9} {:>9} {:>9} {:>10} {:>9} {:>9}  {}\n",
        "scenario",
        "controller",
        "mode",
        "ok",
        "t_end",
        "rms_ey",
        "rms_ey",
        "rms_eth0",
        "max|tau|",
        "sat",
        "gamma0",
        "failure"
    ));
    out.push_str(&format!(
        "{:<26} {:<11} {:<10} {:>5} {:>7} {:>9} {:>9} {:>9} {:>10} {:>9} {:>9}\n",
        "", "", "", "", "[s]", "0-50 [mm]", "40-50[mm]", "40-50[°]", "[N·m]", "[%]", ""
    ));
    let mut partial = false;
    for s in summaries {
        let all = s.windows.get("0-50").copied().flatten();
        let last = s.windows.get("40-50").copied().flatten();
        partial |= [all, last].iter().flatten().any(|w| !w.complete);
        let fail = s.failure.as_deref().unwrap_or("");
        out.push_str(&format!(
            "{:<26} {:<11} {:<10} {:>5} {:>7.2} {:>9} {:>9} {:>9} {:>10} {:>9} {:>9}  {}\n",
            s.scenario,
            s.controller,
            s.mode,
            if s.survived { "yes" } else { "NO" },
            s.t_end,
            cell(all.as_ref(), |w| w.rms_ey, 1e3),
            cell(last.as_ref(), |w| w.rms_ey, 1e3),
            cell(last.as_ref(), |w| w.rms_eth0, 180.0 / std::f64::consts::PI),
            cell(all.as_ref(), |w| w.max_abs_tau_cmd[0].max(w.max_abs_tau_cmd[1]), 1.0),
            cell(all.as_ref(), |w| w.frac_saturated, 100.0),
            sig(s.gamma_hat[0]),
            fail
        ));
    }
    if partial {
        out.push_str("* the run ended before the window's end: the value covers only its start\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_a_sensible_number_of_digits() {
        assert_eq!(sig(3.0e300), "3.00e300");
        assert_eq!(sig(-2.5e-7), "-2.50e-7");
        assert_eq!(sig(0.0), "0.000");
        assert_eq!(sig(53.4812), "53.48");
        assert_eq!(sig(30427.783), "30428");
        assert_eq!(sig(0.14), "0.140");
        assert_eq!(sig(f64::NAN), "NaN");
        assert!(sig(4.2e9).len() < 10);
    }
}
