//! Reading a `ttwr-sim` log back: its metadata and the `/ttwr/control` columns, also from a
//! file that a killed run left without footer (marked truncated), never panicking whatever
//! the bytes.

use std::collections::BTreeMap;
use std::path::Path;

use crate::control_message::{self, FIELDS};
use crate::mcap_log::CONTROL_TOPIC;
use crate::mcap_read::{self, Event};

/// Metadata records in file order: (name, map).
pub type Metadata = Vec<(String, BTreeMap<String, String>)>;

/// How complete a log read back is.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ReadStatus {
    /// The file had its footer: nothing was lost (unless `damaged_chunks` > 0).
    pub complete: bool,
    /// Why the file is incomplete or damaged, `None` when it is neither.
    pub problem: Option<String>,
    /// Rows of the control channel read.
    pub rows: u64,
    /// Messages on every channel read.
    pub messages: u64,
    /// Chunks read.
    pub chunks: u64,
    /// Chunks skipped as damaged.
    pub damaged_chunks: u64,
    /// Control messages that did not decode (skipped).
    pub bad_rows: u64,
}

impl ReadStatus {
    /// Whether anything may be missing: no footer, or damaged chunks or rows skipped.
    pub fn truncated(&self) -> bool {
        !self.complete || self.damaged_chunks > 0 || self.bad_rows > 0
    }
}

/// A log read back.
#[derive(Debug, Clone, Default)]
pub struct LogData {
    /// Its metadata records (none in a truncated log: they are written last).
    pub metadata: Metadata,
    /// One column per name of [`FIELDS`], one row per control loop.
    pub columns: Vec<Vec<f64>>,
    /// Whether it was complete.
    pub status: ReadStatus,
}

/// Reads a log from its bytes.
///
/// # Errors
/// Not an MCAP file, no `/ttwr/control` channel of the `ttwr.ControlLoop` schema (not a ttwr
/// log, or a truncated one with nothing recoverable).
pub fn read_log(bytes: &[u8]) -> Result<LogData, String> {
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut control: Option<u16> = None;
    let mut data = LogData { columns: vec![Vec::new(); FIELDS.len()], ..LogData::default() };
    let mut first_bad: Option<String> = None;
    let end = mcap_read::scan(bytes, &mut |e| match e {
        Event::Schema(s) => {
            schemas.insert(s.id, s.name);
        }
        Event::Channel(c) => {
            let schema_ok = schemas.get(&c.schema_id).is_some_and(|n| n == control_message::SCHEMA_NAME);
            if control.is_none() && c.topic == CONTROL_TOPIC && schema_ok {
                control = Some(c.id);
            }
        }
        Event::Message(m) => {
            data.status.messages += 1;
            if Some(m.channel_id) != control {
                return;
            }
            match control_message::decode(m.data) {
                Ok(v) => {
                    for (c, x) in data.columns.iter_mut().zip(v) {
                        c.push(x);
                    }
                    data.status.rows += 1;
                }
                Err(e) => {
                    data.status.bad_rows += 1;
                    first_bad.get_or_insert(e);
                }
            }
        }
        Event::Metadata(name, map) => data.metadata.push((name, map)),
    })?;
    let mut problem = end.problem.clone();
    if let Some(e) = first_bad {
        let p = format!("{} undecodable control message(s) skipped, first: {e}", data.status.bad_rows);
        problem = Some(problem.map_or(p.clone(), |q| format!("{q}; {p}")));
    }
    data.status.complete = end.complete;
    data.status.problem = problem;
    data.status.chunks = end.chunks;
    data.status.damaged_chunks = end.damaged_chunks;
    if control.is_none() {
        let what = format!("no {CONTROL_TOPIC} channel of schema {}", control_message::SCHEMA_NAME);
        return Err(if end.complete {
            format!("{what}: not a ttwr-sim log")
        } else {
            format!(
                "{what} recovered: truncated log with no complete chunk ({})",
                end.problem.unwrap_or_default()
            )
        });
    }
    // A run that failed at t = 0 has the channel but no message: zero rows, not an error.
    Ok(data)
}

/// Reads the log at `path`; errors name the file.
///
/// # Errors
/// As [`read_log`], and I/O errors.
pub fn read_log_file(path: &Path) -> Result<LogData, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    read_log(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}
