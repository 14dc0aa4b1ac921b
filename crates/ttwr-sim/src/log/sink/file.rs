//! A log file's life, the same for every ttwr log (the single-trailer and the N-trailer ones):
//! created under a temporary name ([`create_log`]), finished with its metadata and summary and
//! then placed, or tagged `interrupted` / `partial` beside its destination ([`finish_log`]).

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::error::SimError;
use crate::log::atomic;
use crate::log::write::McapWriter;
use crate::log::writeback::WritebackFile;

/// What a log file is written through: a buffer for the small records, and a file that starts
/// the write-back of its data as they come (`WritebackFile`).
pub type LogFile = BufWriter<WritebackFile>;

/// Where a created file is written and where it goes once finished.
pub(crate) struct Placement {
    pub(crate) tmp: PathBuf,
    pub(crate) dest: PathBuf,
}

/// Creates a log file for `path` under a temporary name and starts a writer on it with `start`;
/// the writer's [`Placement`] says where the file goes once finished ([`finish_log`]). A writer
/// that cannot start leaves no file behind. The one way every ttwr log begins.
pub(crate) fn create_log<S>(
    path: &Path,
    start: impl FnOnce(LogFile) -> Result<S, SimError>,
) -> Result<(S, Placement), SimError> {
    let (file, tmp) = atomic::create_temp(path)?;
    // The buffer gathers the small records; a chunk (hundreds of KiB) is larger and goes to the
    // file without being copied into it: a 1 MiB buffer took each chunk in and copied it out
    // again, a few per cent of a logged run (docs/performance.md).
    match start(BufWriter::with_capacity(64 << 10, WritebackFile::new(file))) {
        Ok(sink) => Ok((sink, Placement { tmp, dest: path.to_owned() })),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(SimError::in_file(path, e))
        }
    }
}

/// Finishes an MCAP log: its metadata records, the summary section, a flush. A file created
/// under a temporary name ([`Placement`]) then goes to its place when `complete`, or beside it
/// tagged `interrupted` (a signal asked the run to stop) or `partial`; a file that could not be
/// finished is removed and the error names its destination. The one way every ttwr log ends
/// (the single-trailer and the N-trailer logs).
pub(crate) fn finish_log<W: std::io::Write>(
    mut w: McapWriter<W>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    placement: Option<Placement>,
    complete: bool,
) -> Result<(), SimError> {
    let written = (|| -> Result<(), SimError> {
        for (name, map) in &metadata {
            w.write_metadata(name, map)?;
        }
        w.finish()?;
        Ok(())
    })();
    let Some(p) = placement else { return written };
    match written {
        Ok(()) if complete => atomic::place(&p.tmp, &p.dest),
        Ok(()) => atomic::place(&p.tmp, &atomic::tagged_path(&p.dest, incomplete_tag())),
        Err(e) => {
            let _ = std::fs::remove_file(&p.tmp);
            Err(SimError::in_file(&p.dest, e))
        }
    }
}

/// The tag of a log that did not complete: `interrupted` when a signal asked the run to stop,
/// else `partial`.
pub fn incomplete_tag() -> &'static str {
    if crate::interrupt::requested().is_some() { "interrupted" } else { "partial" }
}

/// A JSON value as MCAP metadata: an object's members, each value as JSON text, or the value
/// itself under `value`.
pub(crate) fn json_map(v: &serde_json::Value) -> BTreeMap<String, String> {
    match v {
        serde_json::Value::Object(m) => m.iter().map(|(k, v)| (k.clone(), v.to_string())).collect(),
        other => BTreeMap::from([("value".to_owned(), other.to_string())]),
    }
}
