//! `ttwr-sim paper`: every built-in paper scenario with every controller, in parallel.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use ttwr_sim::log::{self, LogCompression};
use ttwr_sim::run::{
    FolderLock, Job, Limits, is_unfinished, mcap_path, parse_size, run_jobs, table, unfinished_summary,
};
use ttwr_sim::scenario::builtins::{self, NAMES};
use ttwr_sim::{ControllerChoice, Mode, SimError, interrupt};

use super::output::{progress_bar, say};

/// The limits of a run with the largest log `max_log_bytes` (as the flag `--max-log-bytes`).
pub(crate) fn limits(max_log_bytes: &str) -> Result<Limits> {
    let max_log_bytes = parse_size(max_log_bytes, "--max-log-bytes")?;
    Ok(Limits { max_log_bytes, ..Limits::default() })
}

/// Runs the paper's scenarios into `out` (a folder it locks) and writes `out/summary.json`.
pub(crate) fn paper(
    out: PathBuf,
    mode: &str,
    workers: Option<usize>,
    compression: &str,
    max_log_bytes: &str,
) -> Result<ExitCode> {
    let mode: Mode = mode.parse()?;
    let compression: LogCompression = compression.parse()?;
    let limits = limits(max_log_bytes)?;
    let _lock = FolderLock::acquire(&out)?;
    let mut jobs = Vec::new();
    for name in NAMES {
        let scenario = builtins::builtin(name)?;
        for controller in ControllerChoice::ALL {
            jobs.push(Job {
                compression,
                limits,
                ..Job::new(scenario.clone(), controller, mode, Some(mcap_path(&out, name, controller, mode)))
            });
        }
    }
    let bar = progress_bar(jobs.len());
    let results = run_jobs(&jobs, workers, &|| bar.inc(1));
    bar.finish_and_clear();
    let mut summaries = Vec::new();
    let mut stopped_by = None;
    let mut failed = Vec::new();
    for (job, r) in jobs.iter().zip(results) {
        match r {
            Ok(s) => summaries.push(s),
            Err(e) => {
                match e {
                    SimError::Interrupted { signal, .. } => stopped_by = Some(signal),
                    _ => failed.push(format!("{} with {} ({e})", job.scenario.name, job.controller)),
                }
                summaries.push(unfinished_summary(job, &e));
            }
        }
    }
    let path = out.join("summary.json");
    log::write_atomically(&path, serde_json::to_string_pretty(&summaries)?.as_bytes())?;
    say(&table(&summaries))?;
    if !failed.is_empty() {
        eprintln!(
            "error: {} of {} runs failed (summary.json has every run): {}",
            failed.len(),
            summaries.len(),
            failed.join("; ")
        );
    }
    if let Some(signal) = stopped_by {
        let done = summaries.iter().filter(|s| !is_unfinished(s)).count();
        eprintln!(
            "error: interrupted by {}: {done} of {} runs complete; summary.json lists them and the unfinished ones; logs of the interrupted runs are <name>.interrupted.mcap in {}",
            ttwr_sim::error::signal_name(signal),
            summaries.len(),
            out.display()
        );
        return Ok(ExitCode::from(interrupt::exit_code(signal)));
    }
    if !failed.is_empty() {
        return Ok(ExitCode::FAILURE);
    }
    say(&format!("\n{} runs; logs and summary.json in {}\n", summaries.len(), out.display()))?;
    Ok(ExitCode::SUCCESS)
}
