//! Rewriting a log that a killed run left without footer (or with damaged chunks) as a valid,
//! finished MCAP file holding every record that could be trusted. The source is streamed
//! ([`read::scan_reader`]): each valid chunk is read, checked and written out before the
//! next is read, so that a recovery holds a chunk at a time, whatever the file's size. The
//! output's chunks are compressed as the source's first chunk was.

use crate::log::chunk::chunk_header;
use crate::log::format::{MAGIC, OP_CHUNK, OP_FOOTER};
use crate::log::source::Source;
use std::collections::BTreeMap;
use std::io::{Read, Seek, Write};
use std::path::Path;

use crate::error::SimError;
use crate::log::compression::LogCompression;
use crate::log::read::{self, Event};
use crate::log::sink::LIBRARY;
use crate::log::write::McapWriter;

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
    /// The output's chunk compression: the source's (that of its first chunk), or the default
    /// of ttwr's logs for a source without a readable chunk.
    pub compression: LogCompression,
    /// Whether `compression` is the source's (false: the source had no readable chunk, or one
    /// compressed in a way ttwr does not write).
    pub compression_kept: bool,
}

/// Name of the metadata record that a recovered file gains.
pub const RECOVERY_METADATA: &str = "recovery";

/// Rewrites the MCAP bytes `source` to `out` as a finished file, with a [`RECOVERY_METADATA`]
/// record saying what was recovered; as [`recover_from`].
///
/// # Errors
/// `source` is not MCAP at all; MCAP or I/O errors writing `out`.
pub fn recover_into<W: Write>(source: &[u8], out: W) -> Result<Recovery, SimError> {
    recover_from(std::io::Cursor::new(source), out)
}

/// The compression of the chunks of a source whose first chunk is compressed as `name`
/// (`None`: no readable chunk), and whether it is the source's own.
fn kept_compression(name: Option<&str>) -> (LogCompression, bool) {
    match name {
        Some("") => (LogCompression::None, true),
        Some("lz4") => (LogCompression::Lz4, true),
        Some("zstd") => (LogCompression::Zstd, true),
        _ => (LogCompression::default(), false),
    }
}

/// Rewrites the MCAP file that `source` reads (from its start) to `out` as a finished file,
/// streaming it chunk by chunk, with a [`RECOVERY_METADATA`] record saying what was recovered;
/// the chunks are compressed as the source's first chunk ([`Recovery::compression`]).
///
/// # Errors
/// `source` is not MCAP at all or cannot be read; MCAP or I/O errors writing `out`.
pub fn recover_from<R: Read + Seek, W: Write>(mut source: R, out: W) -> Result<Recovery, SimError> {
    let (compression, compression_kept) = kept_compression(first_chunk_compression(&mut source).as_deref());
    let mut writer = McapWriter::new(out, compression, LIBRARY)?;
    let mut schema_ids: BTreeMap<u16, u16> = BTreeMap::new();
    let mut channel_ids: BTreeMap<u16, u16> = BTreeMap::new();
    let mut failed: Option<std::io::Error> = None;
    let mut messages = 0;
    let end = read::scan_reader(source, &mut |e| {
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
        compression,
        compression_kept,
    };
    let mut md = BTreeMap::from([
        ("messages".to_owned(), recovery.messages.to_string()),
        ("chunks".to_owned(), recovery.chunks.to_string()),
        ("damaged_chunks".to_owned(), recovery.damaged_chunks.to_string()),
        ("source_complete".to_owned(), recovery.source_complete.to_string()),
        ("compression".to_owned(), recovery.compression.name().to_owned()),
    ]);
    if let Some(p) = &recovery.problem {
        md.insert("problem".to_owned(), p.clone());
    }
    writer.write_metadata(RECOVERY_METADATA, &md)?;
    writer.finish()?;
    Ok(recovery)
}

/// Where a recovery of `source` goes by default: `<stem>.recovered.mcap` beside it, without the
/// `.incomplete` tag of a killed run's log (`run.incomplete.mcap` → `run.recovered.mcap`).
pub fn default_output(source: &Path) -> std::path::PathBuf {
    let stem = source.file_stem().map_or_else(|| "log".into(), |s| s.to_string_lossy().into_owned());
    let tag = format!(".{}", crate::log::atomic::INCOMPLETE_TAG);
    let stem = stem.strip_suffix(tag.as_str()).unwrap_or(&stem);
    source.with_file_name(format!("{stem}.recovered.mcap"))
}

/// Recovers the log at `source` into the file `out`, streaming it: `out` is written under a
/// temporary name and renamed into place once finished, so that it may be `source` itself.
///
/// # Errors
/// As [`recover_from`], naming the file.
pub fn recover_file(source: &Path, out: &Path) -> Result<Recovery, SimError> {
    let input = std::fs::File::open(source).map_err(|e| SimError::file(source, e))?;
    let (file, tmp) = crate::log::atomic::create_temp(out)?;
    let mut w = std::io::BufWriter::new(file);
    let r = recover_from(std::io::BufReader::with_capacity(128 << 10, input), &mut w)
        .map_err(|e| SimError::in_file(source, e))
        .and_then(|r| w.flush().map(|()| r).map_err(|e| SimError::file(&tmp, e)));
    drop(w);
    match r {
        Ok(r) => crate::log::atomic::place(&tmp, out).map(|()| r),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// The compression of the first chunk of the MCAP file that `reader` reads (`""`: none), found
/// by walking the records' framing from the start up to it, reading nothing else; `None` for a
/// file without a readable chunk or not MCAP at all. What `ttwr-sim recover` keeps.
fn first_chunk_compression<R: Read + Seek>(reader: R) -> Option<String> {
    let mut src = Source::new(reader).ok()?;
    let mut magic = Vec::new();
    src.read_into(MAGIC.len() as u64, "magic", &mut magic).ok()?;
    if magic != MAGIC {
        return None;
    }
    while src.remaining() > 0 {
        let op = src.u8("record opcode").ok()?;
        let len = src.u64("record length").ok()?;
        src.begin_record(len, "record").ok()?;
        match op {
            OP_CHUNK => return chunk_header(&mut src).ok().map(|h| h.compression),
            OP_FOOTER => return None,
            _ => src.end_record().ok()?,
        }
    }
    None
}

#[cfg(test)]
mod default_output_tests {
    use super::default_output;
    use std::path::Path;

    #[test]
    fn a_killed_runs_log_recovers_beside_it_without_its_tag() {
        assert_eq!(default_output(Path::new("o/run.incomplete.mcap")), Path::new("o/run.recovered.mcap"));
        assert_eq!(default_output(Path::new("o/cut.mcap")), Path::new("o/cut.recovered.mcap"));
    }
}
