//! Running scenarios to files: one MCAP log per run, many runs in parallel, and the table and
//! `summary.json` of the `paper` command.

pub(crate) mod folder_lock;
pub(crate) mod limits;
pub(crate) mod prefault;
pub(crate) mod shared_reference;
pub(crate) mod table;

pub use folder_lock::{FolderLock, LOCK_FILE};
pub use limits::{Limits, check_log, check_memory, parse_size};
pub use prefault::{
    PREFAULT_MIN_BYTES, core_is_free, missing_pages, populate, run_with_prefault, runs_in_progress,
    spare_ranges,
};
pub use shared_reference::{SHARED_REFERENCE_BUDGET_BYTES, SharedReference, share_references};
pub use table::{sig, table};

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
use crate::record::summary::Summary;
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
