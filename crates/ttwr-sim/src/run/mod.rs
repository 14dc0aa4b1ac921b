//! Running scenarios to files: one MCAP log per run, many runs in parallel, and the table and
//! `summary.json` of the `paper` command.

pub(crate) mod folder_lock;
pub(crate) mod limits;
pub(crate) mod prefault;
pub(crate) mod shared_reference;

pub use folder_lock::{FolderLock, LOCK_FILE};
pub use limits::{Limits, check_log, check_memory, parse_size};
pub use prefault::{
    PREFAULT_MIN_BYTES, core_is_free, missing_pages, populate, run_with_prefault, runs_in_progress,
    spare_ranges,
};
pub use shared_reference::{SHARED_REFERENCE_BUDGET_BYTES, SharedReference, share_references};

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::SimError;
use crate::scenario::choice::{ControllerChoice, Mode};
use ttwr_core::flat::FlatOutput;

use crate::live::{LiveOptions, LiveRun};
use crate::log::compression::LogCompression;
use crate::log::sink::ThreadedMcapSink;
use crate::record::recorder::Recorder;
use crate::record::summary::{Summary, WindowMetrics};
use crate::scenario::Scenario;
use crate::scenario::flat_output::ScenarioFlat;
use crate::sim::Simulation;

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
    /// Serve the run live while it goes ([`crate::live`]); none: no live view.
    pub live: Option<LiveOptions>,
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
            live: None,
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
    run_job_sharing(job, None)
}

/// Runs one job of a batch, reading its reference from the batch's shared table where it has a
/// share ([`share_references`]), and then says it is done (the last job of a table releases
/// it). The summary is the same, to the bit, with or without the share; without one this is
/// [`run_job`].
///
/// # Errors
/// As [`run_job`].
pub fn run_job_sharing(job: &Job, shared: Option<&SharedReference>) -> Result<Summary, SimError> {
    // Done however the job ends, an early error included.
    struct Done<'a>(Option<&'a SharedReference>);
    impl Drop for Done<'_> {
        fn drop(&mut self) {
            if let Some(s) = self.0 {
                s.done();
            }
        }
    }
    let _done = Done(shared);
    if let Some(signal) = crate::interrupt::requested() {
        return Err(SimError::Interrupted { signal, t_s: None });
    }
    let sim = match shared.and_then(|s| s.table_for(&job.scenario)) {
        Some(table) => {
            Simulation::with_flat(&job.scenario, job.controller, job.mode, ScenarioFlat::Tabulated(table))?
        }
        None => Simulation::new(&job.scenario, job.controller, job.mode)?,
    };
    if job.mcap.is_some() {
        limits::check_log(&job.scenario, job.mode, &job.limits, LOG_LIMIT_OPTION)?;
    }
    match (&job.mcap, &job.live) {
        (mcap, Some(live)) => {
            let mut run = LiveRun::start(&sim, mcap.as_deref(), job.compression, live)?;
            let summary = sim.run(&mut run.sink);
            run.close();
            summary.map_err(|e| in_log(mcap.as_deref(), e))
        }
        (Some(path), None) => {
            let mut sink = ThreadedMcapSink::create(path, &sim, job.compression)?;
            sim.run(&mut sink).map_err(|e| SimError::in_file(path, e))
        }
        (None, None) => sim.run(&mut crate::record::NullSink),
    }
}

/// Runs `jobs` on `workers` threads (all cores when `None`), calling `progress` after each;
/// results come back in the order of `jobs`. Jobs that track the same reference share it
/// ([`share_references`]).
pub fn run_jobs(
    jobs: &[Job],
    workers: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Vec<Result<Summary, SimError>> {
    let shares = share_references(jobs.iter().map(Some));
    let items: Vec<(&Job, Option<SharedReference>)> = jobs.iter().zip(shares).collect();
    parallel_map(&items, workers, |(job, share)| run_job_sharing(job, share.as_ref()), progress)
}

/// Runs one job, also recording every plant sample in memory.
///
/// # Errors
/// As [`run_job`].
pub fn run_job_recorded(job: &Job) -> Result<(Summary, Recorder), SimError> {
    let sim = Simulation::new(&job.scenario, job.controller, job.mode)?;
    let log = Log { mcap: job.mcap.as_deref(), compression: job.compression, live: job.live.as_ref() };
    run_recorded_logged(&sim, log, &job.limits, job.record_every)
}

/// An error of a run that writes `mcap`, naming the file.
fn in_log(mcap: Option<&Path>, e: SimError) -> SimError {
    match mcap {
        Some(path) => SimError::in_file(path, e),
        None => e,
    }
}

/// Where a recorded run's messages go ([`run_recorded_logged`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Log<'a> {
    /// The MCAP file to write (none: no file).
    pub mcap: Option<&'a Path>,
    /// Its chunk compression.
    pub compression: LogCompression,
    /// Serve the run live too ([`crate::live`]).
    pub live: Option<&'a LiveOptions>,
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
    run_recorded_logged(sim, Log { mcap, compression, live: None }, limits, record_every)
}

/// As [`run_recorded_with`], the messages going where `log` says: a file, a live view, both.
///
/// # Errors
/// As [`run_recorded_with`]; [`SimError::Live`] when the live view cannot serve.
pub fn run_recorded_logged<F: FlatOutput<f64> + Clone>(
    sim: &Simulation<F>,
    log: Log<'_>,
    limits: &Limits,
    record_every: u64,
) -> Result<(Summary, Recorder), SimError> {
    let Log { mcap, compression, live } = log;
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
    let summary = match (mcap, live) {
        (mcap, Some(live)) => {
            let mut run = LiveRun::start(sim, mcap, compression, live)?;
            let summary = sim.run(&mut (&mut run.sink, &mut recorder));
            run.close();
            summary.map_err(|e| in_log(mcap, e))?
        }
        (Some(path), None) => {
            let mut sink = (ThreadedMcapSink::create(path, sim, compression)?, &mut recorder);
            sim.run(&mut sink).map_err(|e| SimError::in_file(path, e))?
        }
        (None, None) => crate::run::prefault::run_with_prefault(&mut recorder, |r| sim.run(r))?,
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
        estimator: None,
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

/// Significant digits of the table's numbers: enough to compare runs, no false precision.
const SIGNIFICANT_DIGITS: i32 = 3;

/// A number with three significant digits (`53.5`, `1.79`, `0.0290`); huge or tiny magnitudes
/// (a diverged run's torque) with an exponent (`3.04e4`), so never hundreds of digits; `0` for
/// zero. Integers of four digits keep their units digit (`1235`) rather than switch notation.
pub fn sig(x: f64) -> String {
    let a = x.abs();
    if !x.is_finite() {
        return format!("{x}");
    }
    if a == 0.0 {
        return "0".into();
    }
    // The decade after rounding to the shown digits: 9.996 is shown as 10.0, not 10.00.
    let mut decade = a.log10().floor() as i32;
    let step = 10f64.powi(decade - SIGNIFICANT_DIGITS + 1);
    if (a / step).round() * step >= 10f64.powi(decade + 1) {
        decade += 1;
    }
    if !(-3..4).contains(&decade) {
        let decimals = (SIGNIFICANT_DIGITS - 1) as usize;
        return format!("{x:.decimals$e}");
    }
    let decimals = (SIGNIFICANT_DIGITS - 1 - decade).max(0) as usize;
    format!("{x:.decimals$}")
}

/// A window metric scaled, `-` if the window has none, `*` after it if the run ended before
/// the window's end.
fn cell(w: Option<&WindowMetrics>, v: impl Fn(&WindowMetrics) -> f64, scale: f64) -> String {
    w.map_or_else(|| "-".into(), |w| format!("{}{}", sig(v(w) * scale), if w.complete { "" } else { "*" }))
}

/// A window key "start-end" [s] as numbers, `None` if it is not one.
fn window_bounds(key: &str) -> Option<(f64, f64)> {
    let (start, end) = key.split_once('-')?;
    Some((start.parse().ok()?, end.parse().ok()?))
}

/// The two windows a table row reports: the widest (earliest start, then latest end: the whole
/// run for the default windows) and the latest (latest start, then latest end: the settled end).
fn reported_windows(s: &Summary) -> Option<(String, String)> {
    let bounds: Vec<(&String, (f64, f64))> =
        s.windows.keys().filter_map(|k| window_bounds(k).map(|b| (k, b))).collect();
    let widest = bounds.iter().min_by(|a, b| a.1.0.total_cmp(&b.1.0).then(b.1.1.total_cmp(&a.1.1)))?;
    let latest = bounds.iter().max_by(|a, b| a.1.0.total_cmp(&b.1.0).then(a.1.1.total_cmp(&b.1.1)))?;
    Some((widest.0.clone(), latest.0.clone()))
}

/// A window's header label: what it covers, in seconds.
fn window_label(key: &str) -> String {
    format!("{key} s")
}

/// A plain-text table of summaries: survival, RMS lateral error over the widest window (the whole
/// run by default) and the latest one, the tractor heading error, torque use, the final adaptive
/// bound and failures. Each column's header names the window it covers; a value marked * covers
/// only the part of its window before the run ended.
pub fn table(summaries: &[Summary]) -> String {
    let windows: Vec<Option<(String, String)>> = summaries.iter().map(reported_windows).collect();
    let shared = windows.first().cloned().flatten().filter(|w| windows.iter().all(|x| x.as_ref() == Some(w)));
    let (whole, late) = match &shared {
        Some((whole, late)) => (window_label(whole), window_label(late)),
        None => ("widest".to_owned(), "latest".to_owned()),
    };
    let mut out = String::new();
    let row = |cells: [&str; 12]| {
        format!(
            "{:<26} {:<11} {:<10} {:>5} {:>7} {:>11} {:>11} {:>11} {:>11} {:>11} {:>10}  {}\n",
            cells[0],
            cells[1],
            cells[2],
            cells[3],
            cells[4],
            cells[5],
            cells[6],
            cells[7],
            cells[8],
            cells[9],
            cells[10],
            cells[11]
        )
    };
    out.push_str(&row([
        "scenario",
        "controller",
        "mode",
        "ok",
        "t_end",
        "RMS e_y",
        "RMS e_y",
        "RMS e_th0",
        "max|tau|",
        "saturated",
        "gamma0",
        "failure",
    ]));
    out.push_str(&row(["", "", "", "", "[s]", &whole, &late, &late, &whole, &whole, "at t_end", ""]));
    out.push_str(&row(["", "", "", "", "", "[mm]", "[mm]", "[°]", "[N·m]", "[%]", "", ""]));
    let mut partial = false;
    for (s, w) in summaries.iter().zip(&windows) {
        let pick = |key: Option<&String>| key.and_then(|k| s.windows.get(k).copied().flatten());
        let all = pick(w.as_ref().map(|w| &w.0));
        let last = pick(w.as_ref().map(|w| &w.1));
        partial |= [all, last].iter().flatten().any(|w| !w.complete);
        let t_end = format!("{:.2}", s.t_end);
        out.push_str(&row([
            &s.scenario,
            &s.controller,
            &s.mode,
            if s.survived { "yes" } else { "NO" },
            &t_end,
            &cell(all.as_ref(), |w| w.rms_ey, 1e3),
            &cell(last.as_ref(), |w| w.rms_ey, 1e3),
            &cell(last.as_ref(), |w| w.rms_eth0, 180.0 / std::f64::consts::PI),
            &cell(all.as_ref(), |w| w.max_abs_tau_cmd[0].max(w.max_abs_tau_cmd[1]), 1.0),
            &cell(all.as_ref(), |w| w.frac_saturated, 100.0),
            &sig(s.gamma_hat[0]),
            s.failure.as_deref().unwrap_or(""),
        ]));
    }
    if shared.is_none() {
        out.push_str("windows differ between rows; each row's widest and latest window [s]:\n");
        for (s, w) in summaries.iter().zip(&windows) {
            let (a, b) = w.as_ref().map_or(("none", "none"), |(a, b)| (a.as_str(), b.as_str()));
            out.push_str(&format!("  {} / {} / {}: {a}, {b}\n", s.scenario, s.controller, s.mode));
        }
    }
    out.push_str(
        "gamma0: the adaptive bound's constant term of (57)-(58) when the run ended \
         (it only grows, dγ̂0/dt = β0·‖ε‖; 0 for fldc and robust, which do not adapt it)\n",
    );
    if partial {
        out.push_str("* the run ended before the window's end: the value covers only its start\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_three_significant_digits() {
        assert_eq!(sig(53.4812), "53.5");
        assert_eq!(sig(1.7867), "1.79");
        assert_eq!(sig(0.029), "0.0290");
        assert_eq!(sig(0.0012345), "0.00123");
        assert_eq!(sig(0.14), "0.140");
        assert_eq!(sig(-7.25), "-7.25");
        assert_eq!(sig(1234.6), "1235");
        // Rounding that carries into the next decade keeps three digits.
        assert_eq!(sig(9.996), "10.0");
        assert_eq!(sig(9999.7), "1.00e4");
        assert_eq!(sig(0.0009996), "0.00100");
        assert_eq!(sig(0.00042), "4.20e-4");
        assert_eq!(sig(30427.783), "3.04e4");
        assert_eq!(sig(3.0e300), "3.00e300");
        assert_eq!(sig(-2.5e-7), "-2.50e-7");
        assert_eq!(sig(0.0), "0");
        assert_eq!(sig(f64::NAN), "NaN");
    }

    fn summary(windows: &[(&str, f64)], t_end: f64) -> Summary {
        let metrics = |rms_ey: f64| WindowMetrics {
            rms_ex: 0.0,
            max_ex: 0.0,
            rms_ey,
            max_ey: 0.0,
            rms_eth1: 0.0,
            max_eth1: 0.0,
            rms_eth0: 0.0,
            max_eth0: 0.0,
            max_abs_tau_cmd: [0.5, 0.25],
            frac_saturated: 0.0,
            samples: 1,
            complete: true,
        };
        Summary {
            scenario: "s".into(),
            controller: "fldc".into(),
            mode: "continuous".into(),
            survived: true,
            t_end,
            failure: None,
            gamma_hat: [0.0; 4],
            windows: windows.iter().map(|(k, v)| ((*k).to_owned(), Some(metrics(*v)))).collect(),
            estimator: None,
        }
    }

    #[test]
    fn table_labels_each_column_by_the_window_it_covers() {
        let s = summary(&[("0-20", 0.0123), ("5-20", 0.0045), ("15-20", 0.0011)], 20.0);
        let text = table(&[s]);
        let header: Vec<&str> = text.lines().take(3).collect();
        assert!(header[1].contains("0-20 s") && header[1].contains("15-20 s"), "{text}");
        assert!(!header[1].split_whitespace().any(|t| t == "5-20") && !text.contains("0-50"), "{text}");
        // The widest window's RMS, then the latest's (not the lexicographically first keys).
        let row = text.lines().nth(3).unwrap();
        assert!(row.contains(" 12.3 ") && row.contains(" 1.10 "), "{row}");
        assert!(text.contains("gamma0: the adaptive bound"), "{text}");
    }

    #[test]
    fn table_with_different_windows_per_row_says_which_each_row_uses() {
        let a = summary(&[("0-50", 0.01), ("40-50", 0.002)], 50.0);
        let b = summary(&[("0-10", 0.01), ("8-10", 0.002)], 10.0);
        let text = table(&[a, b]);
        assert!(text.lines().nth(1).unwrap().contains("widest"), "{text}");
        assert!(text.contains("s / fldc / continuous: 0-10, 8-10"), "{text}");
    }
}
