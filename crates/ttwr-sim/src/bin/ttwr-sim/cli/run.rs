//! `ttwr-sim run`: one scenario, single-trailer or N-trailer, its log and its summary.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use ttwr_sim::live::LiveOptions;
use ttwr_sim::log::{self, LogCompression};
use ttwr_sim::run::{FolderLock, Job, check_log, mcap_path, run_jobs, table};
use ttwr_sim::scenario::builtins;
use ttwr_sim::{ControllerChoice, Mode, SimError, interrupt};

use super::output::{progress_bar, say};
use super::paper::limits;

/// The live view's flags of `run`.
pub(crate) struct LiveFlags {
    pub(crate) live: Option<String>,
    pub(crate) speed: Option<String>,
    pub(crate) live_wait: Option<f64>,
}

impl LiveFlags {
    /// The checked options, none without `--live`.
    fn options(&self) -> Result<Option<LiveOptions>> {
        let Some(addr) = self.live.as_deref() else { return Ok(None) };
        let speed = self.speed.as_deref().unwrap_or("1");
        Ok(Some(LiveOptions::parse(
            ("--live", addr),
            ("--speed", speed),
            ("--live-wait", self.live_wait.unwrap_or(0.0)),
        )?))
    }
}

/// `ttwr-sim run` of a single-trailer scenario.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run(
    scenario: &str,
    controller: &str,
    mode: &str,
    out: Option<PathBuf>,
    compression: &str,
    max_log_bytes: &str,
    summary_path: Option<PathBuf>,
    live: &LiveFlags,
) -> Result<ExitCode> {
    let live = live.options()?;
    let s = builtins::resolve(scenario)?;
    let controller: ControllerChoice = controller.parse()?;
    let mode: Mode = mode.parse()?;
    let compression: LogCompression = compression.parse()?;
    let limits = limits(max_log_bytes)?;
    check_log(&s, mode, &limits, "--max-log-bytes")?;
    let path = out.unwrap_or_else(|| mcap_path(&PathBuf::from("out"), &s.name, controller, mode));
    let folder = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    let _lock = FolderLock::acquire(folder)?;
    let job = Job { compression, limits, live, ..Job::new(s, controller, mode, Some(path.clone())) };
    let bar = progress_bar(1);
    let results = run_jobs(std::slice::from_ref(&job), Some(1), &|| bar.inc(1));
    bar.finish_and_clear();
    let summary = match results.into_iter().next().context("no result")? {
        Ok(s) => s,
        Err(e @ SimError::Interrupted { signal, .. }) => {
            eprintln!("error: {e}; log: {}", log::tagged_path(&path, "interrupted").display());
            return Ok(ExitCode::from(interrupt::exit_code(signal)));
        }
        Err(e) => return Err(e.into()),
    };
    say(&table(std::slice::from_ref(&summary)))?;
    // The same object as each entry of `paper`'s summary.json.
    finish_run(&path, summary_path, &summary, summary.survived, summary.failure.as_deref())
}

/// Writes a run's summary (atomically; beside the log unless `summary_path` says where), names
/// both files, and fails with the run's failure if it stopped early.
fn finish_run<S: serde::Serialize>(
    log: &std::path::Path,
    summary_path: Option<PathBuf>,
    summary: &S,
    survived: bool,
    failure: Option<&str>,
) -> Result<ExitCode> {
    let summary_path = summary_path.unwrap_or_else(|| log.with_extension("summary.json"));
    log::write_atomically(&summary_path, serde_json::to_string_pretty(summary)?.as_bytes())
        .with_context(|| format!("{}: cannot write the summary", summary_path.display()))?;
    say(&format!("log: {}\nsummary: {}\n", log.display(), summary_path.display()))?;
    if !survived {
        bail!("the run stopped early: {}", failure.unwrap_or_default());
    }
    Ok(ExitCode::SUCCESS)
}

/// `ttwr-sim run ntrailer-*`: an N-trailer run (docs/ntrailer.md) with its MCAP log and summary.
pub(crate) fn run_chain(
    scenario: &str,
    controller: Option<&str>,
    mode: &str,
    out: Option<PathBuf>,
    compression: &str,
    summary_path: Option<PathBuf>,
) -> Result<ExitCode> {
    use ttwr_sim::ntrailer::run_chain;
    use ttwr_sim::scenario::ChainLawKind;
    let mut s = builtins::ntrailer_builtin(scenario)?;
    if let Some(c) = controller {
        s.controller = ChainLawKind::parse(c).map_err(|e| anyhow::anyhow!("invalid --controller {e}"))?;
    }
    let law = s.controller.name();
    let mode: Mode = mode.parse()?;
    let compression: LogCompression = compression.parse()?;
    let path = out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}__{law}__{mode}.mcap", s.name)));
    let folder = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    let _lock = FolderLock::acquire(folder)?;
    let mut sink = ttwr_sim::ntrailer::ChainMcapSink::create(&path, &s, compression)?;
    let summary = match run_chain(&s, mode, &mut sink) {
        Ok(summary) => summary,
        Err(e @ SimError::Interrupted { signal, .. }) => {
            drop(sink);
            let tag = log::incomplete_tag();
            eprintln!("error: {e}; log: {}", log::tagged_path(&path, tag).display());
            return Ok(ExitCode::from(interrupt::exit_code(signal)));
        }
        Err(e) => return Err(e.into()),
    };
    say(&format!("{}\n", summary.line()))?;
    finish_run(&path, summary_path, &summary, summary.survived, summary.failure.as_deref())
}
