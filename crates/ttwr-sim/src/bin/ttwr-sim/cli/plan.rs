//! `ttwr-sim plan`: a parking manoeuvre planned, checked and driven (docs/planner.md).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use ttwr_sim::Mode;
use ttwr_sim::run::FolderLock;
use ttwr_sim::scenario::builtins;

use super::output::say;

/// `ttwr-sim plan`: plan, check, drive, and write the two logs and the summary.
pub(crate) fn plan_run(plan: &str, out: Option<PathBuf>, mode: &str) -> Result<ExitCode> {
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
