//! Rewriting a log that a killed run left without footer (or with damaged chunks) as a valid,
//! finished MCAP file holding every record that could be trusted.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use crate::error::SimError;
use crate::mcap_log::{LIBRARY, LogCompression};
use crate::mcap_read::{self, Event};
use crate::mcap_write::McapWriter;

/// What a recovery kept.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recovery {
    /// Messages written (every channel).
    pub messages: u64,
    /// Chunks of the source read.
    pub chunks: u64,
    /// Chunks of the source skipped as damaged.
    pub damaged_chunks: u64,
    /// Whether the source was already complete.
    pub source_complete: bool,
    /// What was wrong with the source, if anything.
    pub problem: Option<String>,
}

/// Name of the metadata record that a recovered file gains.
pub const RECOVERY_METADATA: &str = "recovery";

/// Rewrites the MCAP bytes `source` to `out` as a finished file, with a [`RECOVERY_METADATA`]
/// record saying what was recovered.
///
/// # Errors
/// `source` is not MCAP at all; MCAP or I/O errors writing `out`.
pub fn recover_into<W: Write>(source: &[u8], out: W) -> Result<Recovery, SimError> {
    let mut writer = McapWriter::new(out, LogCompression::Lz4, LIBRARY)?;
    let mut schema_ids: BTreeMap<u16, u16> = BTreeMap::new();
    let mut channel_ids: BTreeMap<u16, u16> = BTreeMap::new();
    let mut failed: Option<std::io::Error> = None;
    let mut messages = 0;
    let end = mcap_read::scan(source, &mut |e| {
        if failed.is_some() {
            return;
        }
        let r = match e {
            Event::Schema(s) => writer.add_schema(&s.name, &s.encoding, &s.data).map(|id| {
                schema_ids.insert(s.id, id);
            }),
            Event::Channel(c) => {
                let schema = schema_ids.get(&c.schema_id).copied().unwrap_or(0);
                writer.add_channel(schema, &c.topic, &c.message_encoding, &c.metadata).map(|id| {
                    channel_ids.insert(c.id, id);
                })
            }
            Event::Message(m) => match channel_ids.get(&m.channel_id) {
                Some(&channel_id) => {
                    messages += 1;
                    writer.message_with(channel_id, m.sequence, m.log_time, m.publish_time, |out| {
                        out.extend_from_slice(m.data);
                    })
                }
                None => Ok(()),
            },
            Event::Metadata(name, metadata) => writer.write_metadata(&name, &metadata),
        };
        if let Err(e) = r {
            failed = Some(e);
        }
    })
    .map_err(|e| SimError::Io(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
    if let Some(e) = failed {
        return Err(e.into());
    }
    let recovery = Recovery {
        messages,
        chunks: end.chunks,
        damaged_chunks: end.damaged_chunks,
        source_complete: end.complete,
        problem: end.problem,
    };
    let mut md = BTreeMap::from([
        ("messages".to_owned(), recovery.messages.to_string()),
        ("chunks".to_owned(), recovery.chunks.to_string()),
        ("damaged_chunks".to_owned(), recovery.damaged_chunks.to_string()),
        ("source_complete".to_owned(), recovery.source_complete.to_string()),
    ]);
    if let Some(p) = &recovery.problem {
        md.insert("problem".to_owned(), p.clone());
    }
    writer.write_metadata(RECOVERY_METADATA, &md)?;
    writer.finish()?;
    Ok(recovery)
}

/// Where a recovery of `source` goes by default: `<stem>.recovered.mcap` beside it.
pub fn default_output(source: &Path) -> std::path::PathBuf {
    let stem = source.file_stem().map_or_else(|| "log".into(), |s| s.to_string_lossy().into_owned());
    source.with_file_name(format!("{stem}.recovered.mcap"))
}

/// Recovers the log at `source` into the file `out` (which may be `source` itself: the source
/// is read whole first), written under a temporary name and renamed into place.
///
/// # Errors
/// As [`recover_into`], naming the file.
pub fn recover_file(source: &Path, out: &Path) -> Result<Recovery, SimError> {
    let bytes = std::fs::read(source).map_err(|e| SimError::file(source, e))?;
    let (file, tmp) = crate::atomic::create_temp(out)?;
    let mut w = std::io::BufWriter::new(file);
    let r = recover_into(&bytes, &mut w)
        .map_err(|e| SimError::in_file(source, e))
        .and_then(|r| w.flush().map(|()| r).map_err(|e| SimError::file(&tmp, e)));
    drop(w);
    match r {
        Ok(r) => crate::atomic::place(&tmp, out).map(|()| r),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}
