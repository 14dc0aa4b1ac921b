//! `ttwr-sim`: runs the paper's case studies and user scenarios, writes MCAP logs and summaries.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use ttwr_sim::interrupt;
use ttwr_sim::live::LiveOptions;
use ttwr_sim::log;
use ttwr_sim::log::LogCompression;
use ttwr_sim::run::FolderLock;
use ttwr_sim::run::{
    Job, Limits, check_log, is_unfinished, mcap_path, parse_size, run_jobs, table, unfinished_summary,
};
use ttwr_sim::scenario::builtins::{self, NAMES};
use ttwr_sim::{ControllerChoice, Mode, SimError};

/// Tractor–trailer robot simulator: the paper's FLDC and RAFLDC on an RK4 plant.
#[derive(Parser)]
#[command(name = "ttwr-sim", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Runs every built-in paper scenario with every controller; writes one MCAP per run,
    /// DIR/summary.json, and prints a table.
    Paper {
        /// Output folder.
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
        /// Control mode.
        #[arg(long, default_value = "continuous")]
        mode: String,
        /// Worker threads (default: every core).
        #[arg(long)]
        workers: Option<usize>,
        /// MCAP chunk compression: none, lz4 or zstd.
        #[arg(long, default_value = "zstd")]
        compression: String,
        /// Largest estimated log of a run, e.g. 2GiB, 500M (runs over it are refused).
        #[arg(long, default_value = "2GiB")]
        max_log_bytes: String,
    },
    /// Runs one scenario (a built-in name or a TOML file).
    Run {
        /// Built-in name or path to a TOML scenario.
        scenario: String,
        /// fldc, rafldc, rafldc-sat or robust (docs/robust.md); default robust. An N-trailer
        /// scenario (ntrailer-*) takes chain-cascade (forward) or chain-lq (docs/ntrailer.md).
        #[arg(long)]
        controller: Option<String>,
        /// continuous or sampled.
        #[arg(long, default_value = "continuous")]
        mode: String,
        /// Where the MCAP log goes (default out/<scenario>__<controller>__<mode>.mcap).
        #[arg(long)]
        out: Option<PathBuf>,
        /// MCAP chunk compression: none, lz4 or zstd.
        #[arg(long, default_value = "zstd")]
        compression: String,
        /// Largest estimated log, e.g. 2GiB, 500M (a run over it is refused before it starts).
        #[arg(long, default_value = "2GiB")]
        max_log_bytes: String,
        /// Where the run's summary goes (default: next to the log, <log>.summary.json).
        #[arg(long)]
        summary: Option<PathBuf>,
        /// Serve the run live to the Foxglove app while it goes, on IP:PORT (default
        /// 127.0.0.1:8765; port 0: any free port, said on stderr). docs/foxglove.md.
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = ttwr_sim::live::DEFAULT_ADDR)]
        live: Option<String>,
        /// With --live: times real time (1: real time, 10: ten times faster), or max (unpaced).
        #[arg(long, value_name = "X", requires = "live")]
        speed: Option<String>,
        /// With --live: wait up to this many seconds for a client to subscribe to /ttwr/control
        /// before the run starts (default 0: start at once).
        #[arg(long, value_name = "SECONDS", requires = "live", allow_negative_numbers = true)]
        live_wait: Option<f64>,
    },
    /// Rewrites a log that a killed run left without footer (or with damaged chunks) as a
    /// valid one, keeping every complete chunk.
    Recover {
        /// The damaged log.
        file: PathBuf,
        /// Where the valid log goes (default <name>.recovered.mcap beside it).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Lists the built-in scenarios.
    Scenarios,
    /// Lists the controllers: name, equations, what each assumes.
    Controllers,
    /// Prints a built-in scenario (or plan, plan-*) as TOML, every field written out, to edit
    /// and run.
    Show {
        /// Built-in name.
        name: String,
    },
    /// Plans a parking manoeuvre (a built-in plan-* or a TOML file with [plan]) and drives it:
    /// DIR/plan.mcap (obstacles, path, footprints), DIR/run.mcap, DIR/summary.json
    /// (docs/planner.md).
    Plan {
        /// Built-in plan name or path to a plan TOML file.
        plan: String,
        /// Output folder (default out/<plan name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// continuous or sampled (33 ms).
        #[arg(long, default_value = "sampled")]
        mode: String,
    },
    /// Lists the built-in plans.
    Plans,
}

fn progress_bar(n: usize) -> ProgressBar {
    let bar = ProgressBar::new(n as u64);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} runs [{elapsed_precise}] {msg}") {
        bar.set_style(style);
    }
    bar
}

fn limits(max_log_bytes: &str) -> Result<Limits> {
    let max_log_bytes = parse_size(max_log_bytes, "--max-log-bytes")?;
    Ok(Limits { max_log_bytes, ..Limits::default() })
}

fn paper(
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

/// The live view's flags of `run`.
struct LiveFlags {
    live: Option<String>,
    speed: Option<String>,
    live_wait: Option<f64>,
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

#[allow(clippy::too_many_arguments)]
fn run(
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
            eprintln!("error: {e}; log: {}", ttwr_sim::log::tagged_path(&path, "interrupted").display());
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
fn run_chain(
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
        s.controller = ChainLawKind::from_name(c).ok_or_else(|| {
            anyhow::anyhow!(
                "invalid --controller `{c}`: {scenario} is an N-trailer scenario, whose controllers are chain-cascade and chain-lq"
            )
        })?;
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
            let tag = ttwr_sim::log::incomplete_tag();
            eprintln!("error: {e}; log: {}", ttwr_sim::log::tagged_path(&path, tag).display());
            return Ok(ExitCode::from(interrupt::exit_code(signal)));
        }
        Err(e) => return Err(e.into()),
    };
    say(&format!("{}\n", summary.line()))?;
    finish_run(&path, summary_path, &summary, summary.survived, summary.failure.as_deref())
}

/// `ttwr-sim plan`: plan, check, drive, and write the two logs and the summary.
fn plan_run(plan: &str, out: Option<PathBuf>, mode: &str) -> Result<ExitCode> {
    let file = builtins::resolve_plan(plan)?;
    let mode: Mode = mode.parse()?;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&file.plan.name));
    std::fs::create_dir_all(&dir).with_context(|| format!("{}", dir.display()))?;
    let _lock = FolderLock::acquire(&dir)?;
    let summary = ttwr_sim::plan::plan_and_track(&file, mode, &dir)?;
    say(&summary.lines())?;
    say(&format!(
        "plan: {}\nrun: {}\nsummary: {}\n",
        dir.join("plan.mcap").display(),
        dir.join("run.mcap").display(),
        dir.join("summary.json").display()
    ))?;
    if !summary.survived {
        bail!("the run stopped early: {}", summary.failure.unwrap_or_default());
    }
    Ok(ExitCode::SUCCESS)
}

fn recover(file: &std::path::Path, out: Option<PathBuf>) -> Result<()> {
    let out = out.unwrap_or_else(|| ttwr_sim::log::default_output(file));
    let r = ttwr_sim::log::recover_file(file, &out)?;
    let state = match &r.problem {
        None => "the source was complete".to_owned(),
        Some(p) => format!("the source was damaged: {p}"),
    };
    // The chunks' compression is said: a recovery that changed it would otherwise go unseen.
    let compression = if r.compression_kept {
        format!("{} chunks, as the source's", r.compression.name())
    } else {
        format!("{} chunks: the source has no chunk ttwr reads", r.compression.name())
    };
    say(&format!(
        "{} messages from {} chunks ({} damaged chunks skipped) written to {} ({compression}); {state}\n",
        r.messages,
        r.chunks,
        r.damaged_chunks,
        out.display()
    ))
}

/// Writes `text` to standard output. A reader that closed the pipe (`ttwr-sim ... | head`) is
/// not an error of ours: [`main`] ends quietly on it instead of the panic of `print!`.
fn say(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.flush()?;
    Ok(())
}

/// Whether `e` is standard output's reader having gone away.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// An error and its causes on one line, each said once.
fn one_line(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string().split_whitespace().collect::<Vec<_>>().join(" ");
        if text.is_empty() || out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Err(e) = interrupt::install() {
        eprintln!("warning: SIGINT/SIGTERM will stop at once, logs unfinished: {e}");
    }
    let done = |r: Result<()>| r.map(|()| ExitCode::SUCCESS);
    let result = match cli.command {
        Command::Paper { out, mode, workers, compression, max_log_bytes } => {
            paper(out, &mode, workers, &compression, &max_log_bytes)
        }
        Command::Run {
            scenario,
            controller,
            mode,
            out,
            compression,
            max_log_bytes,
            summary,
            live,
            speed,
            live_wait,
        } => {
            let live = LiveFlags { live, speed, live_wait };
            if builtins::NTRAILER_NAMES.contains(&scenario.as_str()) {
                if live.live.is_some() {
                    Err(anyhow::anyhow!(
                        "invalid --live: {scenario} is an N-trailer scenario, which has no live view yet"
                    ))
                } else {
                    run_chain(&scenario, controller.as_deref(), &mode, out, &compression, summary)
                }
            } else {
                let controller = controller.as_deref().unwrap_or(ControllerChoice::DEFAULT.name());
                run(&scenario, controller, &mode, out, &compression, &max_log_bytes, summary, &live)
            }
        }
        Command::Recover { file, out } => done(recover(&file, out)),
        Command::Scenarios => done(
            builtins::names()
                .try_for_each(|name| {
                    let d = builtins::builtin(name).map(|s| s.description).unwrap_or_default();
                    say(&format!("{name:<26} {d}\n"))
                })
                .and_then(|()| {
                    builtins::NTRAILER_NAMES.iter().try_for_each(|name| {
                        let d = builtins::ntrailer_builtin(name).map(|s| s.description).unwrap_or_default();
                        say(&format!("{name:<26} {d}\n"))
                    })
                }),
        ),
        Command::Controllers => done(
            ControllerChoice::ALL
                .iter()
                .try_for_each(|c| say(&format!("{:<11} {}\n", c.name(), c.summary()))),
        ),
        Command::Show { name } if name.starts_with("plan-") => done(
            builtins::plan_builtin(&name).and_then(|p| p.to_toml()).map_err(Into::into).and_then(|t| say(&t)),
        ),
        Command::Show { name } => {
            done(builtins::builtin(&name).and_then(|s| s.to_toml()).map_err(Into::into).and_then(|t| say(&t)))
        }
        Command::Plan { plan, out, mode } => plan_run(&plan, out, &mode),
        Command::Plans => done(builtins::PLAN_NAMES.iter().try_for_each(|name| {
            let d = builtins::plan_builtin(name)
                .map(|p| format!("{} trailer(s), {} obstacle(s)", p.plan.trailers, p.plan.obstacles.len()))
                .unwrap_or_default();
            say(&format!("{name:<26} {d}\n"))
        })),
    };
    match result {
        Ok(code) => code,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}
