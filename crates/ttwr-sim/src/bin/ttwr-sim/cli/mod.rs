//! The command-line program `ttwr-sim`: a client of the `ttwr_sim` library's public API and of
//! nothing else. One module per subcommand; `args` holds the flags, `output` what is said.

mod args;
mod lists;
mod output;
mod paper;
mod plan;
mod recover;
mod run;

use std::process::ExitCode;

use anyhow::Result;
use clap::Parser;
use ttwr_sim::scenario::builtins;
use ttwr_sim::{ControllerChoice, interrupt};

use args::{Cli, Command};
use output::{is_broken_pipe, one_line};
use run::LiveFlags;

/// Parses the command line, runs the subcommand and turns its result into the exit code: an
/// error is one line on standard error; a reader that closed standard output is no error.
pub(crate) fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Err(e) = interrupt::install() {
        eprintln!("warning: SIGINT/SIGTERM will stop at once, logs unfinished: {e}");
    }
    match dispatch(cli.command) {
        Ok(code) => code,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}

/// Runs one subcommand.
fn dispatch(command: Command) -> Result<ExitCode> {
    let done = |r: Result<()>| r.map(|()| ExitCode::SUCCESS);
    match command {
        Command::Paper { out, mode, workers, compression, max_log_bytes } => {
            paper::paper(out, &mode, workers, &compression, &max_log_bytes)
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
            if !builtins::NTRAILER_NAMES.contains(&scenario.as_str()) {
                let controller = controller.as_deref().unwrap_or(ControllerChoice::DEFAULT.name());
                return run::run(
                    &scenario,
                    controller,
                    &mode,
                    out,
                    &compression,
                    &max_log_bytes,
                    summary,
                    &live,
                );
            }
            if live.live.is_some() {
                anyhow::bail!(
                    "invalid --live: {scenario} is an N-trailer scenario, which has no live view yet"
                );
            }
            run::run_chain(&scenario, controller.as_deref(), &mode, out, &compression, summary)
        }
        Command::Recover { file, out } => done(recover::recover(&file, out)),
        Command::Scenarios => done(lists::scenarios()),
        Command::Controllers => done(lists::controllers()),
        Command::Show { name } => done(lists::show(&name)),
        Command::Plan { plan, out, mode } => plan::plan_run(&plan, out, &mode),
        Command::Plans => done(lists::plans()),
    }
}
