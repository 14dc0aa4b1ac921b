//! Reading a `ttwr-sim` log back: its metadata and the columns of one flat message (the
//! `/ttwr/control` loop by default, [`ReadOptions::of`] another one), also from a
//! file that a killed run left without footer (marked truncated), never panicking whatever
//! the bytes. A file is streamed chunk by chunk ([`crate::log::read::scan_reader`]): what a read
//! holds is one chunk and the columns it keeps ([`ReadOptions`]), not the file.

use std::collections::BTreeMap;
use std::io::{Read, Seek};
use std::path::Path;

use crate::log::flat_message::decode_into;
use crate::log::read::{self, Event};
pub use crate::log::read_options::ReadOptions;

/// Metadata records in file order: (name, map).
pub type Metadata = Vec<(String, BTreeMap<String, String>)>;

/// How complete a log read back is.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ReadStatus {
    /// The file had its footer: nothing was lost (unless `damaged_chunks` > 0).
    pub complete: bool,
    /// Why the file is incomplete or damaged, `None` when it is neither.
    pub problem: Option<String>,
    /// Rows kept: the messages read (control loops by default), one in `record_every`
    /// ([`ReadOptions`]).
    pub rows: u64,
    /// Messages of the read's topic read from the file (decoded), before `record_every` kept
    /// some of them.
    pub rows_logged: u64,
    /// Messages on every channel read.
    pub messages: u64,
    /// Chunks read.
    pub chunks: u64,
    /// Chunks skipped as damaged.
    pub damaged_chunks: u64,
    /// Messages of the read's topic that did not decode (skipped).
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
    /// The fields read (of the message's, in its order): every one by default, those of
    /// [`ReadOptions::with_columns`] otherwise.
    pub fields: Vec<&'static str>,
    /// One column per name of `fields`, one row per message kept.
    pub columns: Vec<Vec<f64>>,
    /// Whether it was complete.
    pub status: ReadStatus,
}

/// Reads a log from its bytes, every field of every row.
///
/// # Errors
/// As [`read_log_from`].
pub fn read_log(bytes: &[u8]) -> Result<LogData, String> {
    read_log_from(std::io::Cursor::new(bytes), &ReadOptions::default())
}

/// Reads the log that `reader` reads (from its start), chunk by chunk, keeping the fields and
/// rows of `options`: memory of one chunk plus the columns kept, whatever the file's size.
///
/// # Errors
/// Not an MCAP file, no channel of the message's topic and schema (`/ttwr/control` of
/// `ttwr.ControlLoop` by default: not a ttwr log, or a truncated one with nothing
/// recoverable), I/O errors of `reader`.
pub fn read_log_from<R: Read + Seek>(reader: R, options: &ReadOptions) -> Result<LogData, String> {
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    // The channel of the message read: the first of its topic and schema.
    let mut wanted: Option<u16> = None;
    let message = options.message();
    let keep = options.field_indexes();
    let mut values = vec![0.0; message.fields.len()];
    let mut data = LogData {
        fields: options.field_names(),
        columns: vec![Vec::new(); keep.len()],
        ..LogData::default()
    };
    let mut first_bad: Option<String> = None;
    let end = read::scan_reader(reader, &mut |e| match e {
        Event::Schema(s) => {
            schemas.insert(s.id, s.name);
        }
        Event::Channel(c) => {
            let schema_ok = schemas.get(&c.schema_id).is_some_and(|n| n == message.schema_name);
            if wanted.is_none() && c.topic == message.topic && schema_ok {
                wanted = Some(c.id);
            }
        }
        Event::Message(m) => {
            data.status.messages += 1;
            if Some(m.channel_id) != wanted {
                return;
            }
            // Every message is decoded, kept or not: an undecodable one is no row, so that the
            // rows kept are those of a read of every row, one in `record_every`.
            match decode_into(m.data, &mut values) {
                Ok(()) => {
                    if options.keeps_row(data.status.rows_logged) {
                        for (c, &i) in data.columns.iter_mut().zip(keep) {
                            c.push(values.get(i).copied().unwrap_or(f64::NAN));
                        }
                        data.status.rows += 1;
                    }
                    data.status.rows_logged += 1;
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
        let p =
            format!("{} undecodable {} message(s) skipped, first: {e}", data.status.bad_rows, message.topic);
        problem = Some(problem.map_or(p.clone(), |q| format!("{q}; {p}")));
    }
    data.status.complete = end.complete;
    data.status.problem = problem;
    data.status.chunks = end.chunks;
    data.status.damaged_chunks = end.damaged_chunks;
    if wanted.is_none() {
        let what = format!("no {} channel of schema {}", message.topic, message.schema_name);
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

/// Reads the log at `path`, every field of every row; errors name the file.
///
/// # Errors
/// As [`read_log_file_with`].
pub fn read_log_file(path: &Path) -> Result<LogData, String> {
    read_log_file_with(path, &ReadOptions::default())
}

/// Reads the log at `path` chunk by chunk, keeping the fields and rows of `options`; errors
/// name the file.
///
/// # Errors
/// As [`read_log_from`], and the file cannot be opened.
pub fn read_log_file_with(path: &Path, options: &ReadOptions) -> Result<LogData, String> {
    let named = |e: String| format!("{}: {e}", path.display());
    let file = std::fs::File::open(path).map_err(|e| named(e.to_string()))?;
    // The buffer serves the small reads of the records' framing; a chunk's bytes go through it
    // to the decompressor (128 KiB: a few reads per 512 KiB chunk).
    read_log_from(std::io::BufReader::with_capacity(128 << 10, file), options).map_err(named)
}
