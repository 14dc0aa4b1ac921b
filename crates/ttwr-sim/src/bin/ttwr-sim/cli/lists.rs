//! The listing subcommands: `scenarios`, `controllers`, `plans` and `show`.

use anyhow::Result;
use ttwr_sim::ControllerChoice;
use ttwr_sim::scenario::builtins;

use super::output::say;

/// `ttwr-sim scenarios`: every built-in scenario, single-trailer then N-trailer, with its
/// description.
pub(crate) fn scenarios() -> Result<()> {
    for name in builtins::names() {
        let d = builtins::builtin(name).map(|s| s.description).unwrap_or_default();
        say(&format!("{name:<26} {d}\n"))?;
    }
    for name in builtins::NTRAILER_NAMES {
        let d = builtins::ntrailer_builtin(name).map(|s| s.description).unwrap_or_default();
        say(&format!("{name:<26} {d}\n"))?;
    }
    Ok(())
}

/// `ttwr-sim controllers`: name, equations, what each assumes.
pub(crate) fn controllers() -> Result<()> {
    ControllerChoice::ALL.iter().try_for_each(|c| say(&format!("{:<11} {}\n", c.name(), c.summary())))
}

/// `ttwr-sim plans`: every built-in plan with its trailers and obstacles.
pub(crate) fn plans() -> Result<()> {
    builtins::PLAN_NAMES.iter().try_for_each(|name| {
        let d = builtins::plan_builtin(name)
            .map(|p| format!("{} trailer(s), {} obstacle(s)", p.plan.trailers, p.plan.obstacles.len()))
            .unwrap_or_default();
        say(&format!("{name:<26} {d}\n"))
    })
}

/// `ttwr-sim show NAME`: a built-in scenario or plan (plan-*) as TOML, every field written out.
pub(crate) fn show(name: &str) -> Result<()> {
    let toml = if name.starts_with("plan-") {
        builtins::plan_builtin(name).and_then(|p| p.to_toml())?
    } else {
        builtins::builtin(name).and_then(|s| s.to_toml())?
    };
    say(&toml)
}
