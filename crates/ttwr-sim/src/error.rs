//! Errors of the simulator and its inputs.

use std::path::{Path, PathBuf};
use thiserror::Error;

/// Everything that can stop the simulator before or while it runs.
#[derive(Debug, Error)]
pub enum SimError {
    /// A scenario field is out of range.
    #[error("invalid scenario field `{field}`: {reason}")]
    InvalidScenario {
        /// The field.
        field: String,
        /// Why.
        reason: String,
    },
    /// The TOML document does not parse into a scenario.
    #[error("malformed scenario TOML: {0}")]
    Toml(String),
    /// No built-in scenario of that name.
    #[error("unknown scenario `{0}` (try `ttwr-sim scenarios`)")]
    UnknownScenario(String),
    /// No controller of that name.
    #[error("unknown controller `{0}`: expected fldc, rafldc, rafldc-sat or robust")]
    UnknownController(String),
    /// No mode of that name.
    #[error("unknown mode `{0}`: expected continuous or sampled")]
    UnknownMode(String),
    /// A core computation refused its input while building the run.
    #[error("{0}")]
    Core(#[from] ttwr_core::Error),
    /// File or log I/O.
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// JSON encoding failed.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
    /// A signal asked the run to stop: at `t_s` \[s\] of simulated time, or before it started.
    #[error("{}", interrupted_message(*signal, *t_s))]
    Interrupted {
        /// The signal's number.
        signal: i32,
        /// When the run stopped, `None` if it never started.
        t_s: Option<f64>,
    },
    /// The run's log or record would exceed a size limit (the message gives the estimate).
    #[error("{0}")]
    TooLarge(String),
    /// The planner found no plan (`ttwr_core::plan::PlanError`, whose message names the cause).
    #[error("no plan: {0}")]
    Plan(String),
    /// A command-line option or argument is out of range.
    #[error("invalid {option}: {reason}")]
    InvalidArgument {
        /// The option, e.g. `--compression`.
        option: String,
        /// Why.
        reason: String,
    },
    /// The live view cannot serve on its address (in use, not this machine's).
    #[error("{option} {addr}: {reason}")]
    Live {
        /// The option, `--live` or `live=`.
        option: String,
        /// The address asked for.
        addr: String,
        /// Why.
        reason: String,
    },
    /// Another run holds the output folder's lock.
    #[error(
        "output folder {} is in use by another ttwr-sim run (its lock file .ttwr-sim.lock is held); wait for that run or choose another --out",
        .0.display()
    )]
    FolderInUse(PathBuf),
    /// An I/O error on a named file (the path is said once, the error once).
    #[error("{}: {error}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        error: std::io::Error,
    },
    /// Any other error about a named file.
    #[error("{}: {error}", path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        error: Box<SimError>,
    },
}

/// The name of a signal number ("SIGINT", "SIGTERM", else "signal N"): the error messages of an
/// interrupted run name it (here, below the run room that catches the signals).
pub fn signal_name(signal: i32) -> String {
    match signal {
        s if s == signal_hook::consts::SIGINT => "SIGINT".to_owned(),
        s if s == signal_hook::consts::SIGTERM => "SIGTERM".to_owned(),
        s => format!("signal {s}"),
    }
}

fn interrupted_message(signal: i32, t_s: Option<f64>) -> String {
    let name = signal_name(signal);
    match t_s {
        Some(t) => format!("interrupted by {name} at t = {t:.3} s"),
        None => format!("not run: interrupted by {name} before it started"),
    }
}

impl SimError {
    /// A TOML error of `text` on one line: the message and where (line, column).
    /// The key the error is at is named first (`sensors.camera.rate_hz: invalid type: ...`),
    /// since the TOML parser's own message names only the type it expected.
    pub fn toml(text: &str, e: &toml::de::Error) -> Self {
        let message = e.message().trim().replace('\n', " ");
        let Some(before) = e.span().and_then(|span| text.get(..span.start.min(text.len()))) else {
            return SimError::Toml(message);
        };
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        let key = key_at(text, before.len())
            .filter(|k| !message.contains(&format!("`{k}`")))
            .map_or_else(String::new, |k| format!("`{k}`: "));
        SimError::Toml(format!("{key}{message} (line {line}, column {column})"))
    }

    /// An I/O error on `path`.
    pub fn file(path: &Path, error: std::io::Error) -> Self {
        SimError::File { path: path.to_owned(), error }
    }

    /// `error` about `path` (an error that already names a file is kept as it is).
    pub fn in_file(path: &Path, error: SimError) -> Self {
        match error {
            SimError::Io(e) => Self::file(path, e),
            e @ (SimError::File { .. }
            | SimError::InFile { .. }
            | SimError::Interrupted { .. }
            | SimError::FolderInUse(_)) => e,
            e => SimError::InFile { path: path.to_owned(), error: Box::new(e) },
        }
    }

    pub(crate) fn invalid(field: &str, reason: &str) -> Self {
        SimError::InvalidScenario { field: field.to_owned(), reason: reason.to_owned() }
    }
}

/// The dotted key of the TOML line holding byte `offset` of `text` (`sensors.camera.rate_hz`:
/// the key before `=` under the last table header), or the header's table when the offset is
/// on a header; None when the line has neither.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let start = text.get(..offset)?.rfind('\n').map_or(0, |i| i + 1);
    let end = text.get(offset..)?.find('\n').map_or(text.len(), |i| offset + i);
    let line = text.get(start..end)?.trim();
    if line.starts_with('[') {
        return header_table(line);
    }
    let key = line.split('=').next()?.trim().trim_matches('"');
    if key.is_empty() || key.len() == line.len() {
        return None;
    }
    let table = text.get(..start)?.lines().rev().map(str::trim).find(|l| l.starts_with('['));
    Some(match table.and_then(header_table) {
        Some(t) => format!("{t}.{key}"),
        None => key.to_owned(),
    })
}

/// The table a header line names (`[sensors.camera]` → `sensors.camera`, `[[axes]]` → `axes`).
fn header_table(line: &str) -> Option<String> {
    let inner = line.trim_start_matches('[');
    let name = inner.split(']').next()?.trim();
    (!name.is_empty()).then(|| name.to_owned())
}
