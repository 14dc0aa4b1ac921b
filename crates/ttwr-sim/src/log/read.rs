//! A defensive MCAP reader: walks the records of a file from its start, checks every length
//! against the bytes that remain before it takes (or allocates) anything, and recovers what a
//! file without footer (a killed run) still holds, chunk by chunk. The file is read as it is
//! walked ([`scan_reader`], on the private `mcap_source`), one record and one decompressed chunk
//! at a time, so that its memory is bounded by the largest chunk, not by the file.
//!
//! Whatever the bytes, [`scan`] returns: an error for a file that is not MCAP at all, otherwise
//! a [`ScanEnd`] that says whether the file was complete and, if not, why the walk stopped. A
//! chunk is delivered only once all of it decompressed, matched its CRC and parsed; a damaged
//! chunk whose framing is intact is skipped and counted, and the walk goes on after it.

use std::collections::{BTreeMap, BTreeSet};
use std::io::{Read, Seek};

use crate::log::chunk::chunk_header;
use crate::log::cursor::{Bad, Cursor};
pub use crate::log::format::MAGIC;
use crate::log::format::{
    MAX_CHUNK_BYTES, OP_CHANNEL, OP_CHUNK, OP_FOOTER, OP_HEADER, OP_MESSAGE, OP_METADATA, OP_SCHEMA,
};
use crate::log::source::{Fail, Source};

/// The largest record other than a chunk that is read (a schema, channel, message or metadata
/// record outside chunks) \[bytes\]: a larger one is skipped as damaged, unread, so that a walk
/// never holds more than this and a chunk, whatever the file claims.
pub const MAX_RECORD_BYTES: u64 = MAX_CHUNK_BYTES;

/// A schema record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Schema {
    /// Its id in the file.
    pub id: u16,
    /// Its name, e.g. `ttwr.ControlLoop`.
    pub name: String,
    /// `protobuf`, `jsonschema`, ...
    pub encoding: String,
    /// The schema itself.
    pub data: Vec<u8>,
}

/// A channel record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    /// Its id in the file.
    pub id: u16,
    /// The id of its schema (0: none).
    pub schema_id: u16,
    /// Its topic.
    pub topic: String,
    /// `protobuf`, `json`, ...
    pub message_encoding: String,
    /// User metadata.
    pub metadata: BTreeMap<String, String>,
}

/// A message, borrowed from the file or from its decompressed chunk.
#[derive(Debug, Clone, Copy)]
pub struct Message<'a> {
    /// Its channel's id.
    pub channel_id: u16,
    /// Sequence number.
    pub sequence: u32,
    /// Log time \[ns\].
    pub log_time: u64,
    /// Publish time \[ns\].
    pub publish_time: u64,
    /// Payload.
    pub data: &'a [u8],
}

/// What the walk finds, in file order. Schemas and channels come once each, before any message
/// that needs them.
#[derive(Debug)]
pub enum Event<'a> {
    /// A schema.
    Schema(Schema),
    /// A channel.
    Channel(Channel),
    /// A message on a channel already delivered.
    Message(Message<'a>),
    /// A metadata record: name and map.
    Metadata(String, BTreeMap<String, String>),
}

/// How a walk over a file ended.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ScanEnd {
    /// The file had its footer and closing magic.
    pub complete: bool,
    /// Why the walk stopped early or what it skipped; `None` for a complete, undamaged file.
    pub problem: Option<String>,
    /// Chunks delivered.
    pub chunks: u64,
    /// Chunks skipped because their content was damaged.
    pub damaged_chunks: u64,
    /// Messages delivered.
    pub messages: u64,
    /// Bytes of the file walked over (up to the first unreadable record).
    pub bytes_read: u64,
}

/// A parsed record of the data section.
enum Record<'a> {
    Schema(Schema),
    Channel(Channel),
    Message(Message<'a>),
    /// A chunk inside a chunk (refused); the top level reads chunks itself ([`chunk_header`]).
    Chunk,
    Metadata(String, BTreeMap<String, String>),
    Footer,
    Other,
}

fn parse_record(op: u8, body: &[u8]) -> Result<Record<'_>, Bad> {
    let mut c = Cursor::new(body);
    Ok(match op {
        OP_SCHEMA => Record::Schema(Schema {
            id: c.u16("schema id")?,
            name: c.string("schema name")?,
            encoding: c.string("schema encoding")?,
            data: c.bytes32("schema data")?.to_vec(),
        }),
        OP_CHANNEL => Record::Channel(Channel {
            id: c.u16("channel id")?,
            schema_id: c.u16("channel schema id")?,
            topic: c.string("channel topic")?,
            message_encoding: c.string("channel message encoding")?,
            metadata: c.map("channel metadata")?,
        }),
        OP_MESSAGE => Record::Message(Message {
            channel_id: c.u16("message channel id")?,
            sequence: c.u32("message sequence")?,
            log_time: c.u64("message log time")?,
            publish_time: c.u64("message publish time")?,
            data: c.rest(),
        }),
        OP_CHUNK => Record::Chunk,
        OP_METADATA => Record::Metadata(c.string("metadata name")?, c.map("metadata")?),
        OP_FOOTER => Record::Footer,
        _ => Record::Other,
    })
}

/// The walk's state: what was delivered so far.
struct Walker<'v> {
    schemas: BTreeSet<u16>,
    channels: BTreeSet<u16>,
    visit: &'v mut dyn FnMut(Event<'_>),
    end: ScanEnd,
}

impl Walker<'_> {
    /// Delivers one record (not a chunk or footer); `check_only` validates without delivering.
    fn deliver(&mut self, rec: Record<'_>, check_only: bool, pending: &mut Pending) -> Result<(), Bad> {
        match rec {
            Record::Schema(s) => {
                if !self.schemas.contains(&s.id) && pending.schemas.insert(s.id) && !check_only {
                    self.schemas.insert(s.id);
                    (self.visit)(Event::Schema(s));
                }
            }
            Record::Channel(ch) => {
                if ch.schema_id != 0
                    && !self.schemas.contains(&ch.schema_id)
                    && !pending.schemas.contains(&ch.schema_id)
                {
                    return Err(format!("channel {} names unknown schema {}", ch.id, ch.schema_id));
                }
                if !self.channels.contains(&ch.id) && pending.channels.insert(ch.id) && !check_only {
                    self.channels.insert(ch.id);
                    (self.visit)(Event::Channel(ch));
                }
            }
            Record::Message(m) => {
                if !self.channels.contains(&m.channel_id) && !pending.channels.contains(&m.channel_id) {
                    return Err(format!("message on unknown channel {}", m.channel_id));
                }
                if !check_only {
                    self.end.messages += 1;
                    (self.visit)(Event::Message(m));
                }
            }
            Record::Metadata(name, map) => {
                if !check_only {
                    (self.visit)(Event::Metadata(name, map));
                }
            }
            Record::Chunk => return Err("chunk inside a chunk".to_owned()),
            Record::Footer => return Err("footer inside a chunk".to_owned()),
            Record::Other => {}
        }
        Ok(())
    }

    /// Walks the records of `data` (a chunk's content), validating all before delivering any.
    fn chunk(&mut self, data: &[u8]) -> Result<(), Bad> {
        for check_only in [true, false] {
            let mut pending = Pending::default();
            let mut c = Cursor::new(data);
            while c.remaining() > 0 {
                let op = c.u8("record opcode")?;
                let len = c.u64("record length")?;
                let body = c.take(len, "record")?;
                let rec = parse_record(op, body)?;
                self.deliver(rec, check_only, &mut pending)?;
            }
        }
        Ok(())
    }
}

/// Ids first seen in the chunk being checked.
#[derive(Default)]
struct Pending {
    schemas: BTreeSet<u16>,
    channels: BTreeSet<u16>,
}

/// The damaged records of a walk: how many, and what was wrong with the first.
#[derive(Default)]
struct Damage {
    count: u64,
    first: Option<String>,
}

impl Damage {
    /// Counts one more; `what` says what is wrong with it, made only for the first.
    fn push_with(&mut self, what: impl FnOnce() -> String) {
        self.count += 1;
        if self.first.is_none() {
            self.first = Some(what());
        }
    }
}

/// Walks `bytes` as an MCAP file, calling `visit` for every schema, channel, message and
/// metadata record it can trust; as [`scan_reader`] over the bytes.
///
/// # Errors
/// The file does not start with the MCAP magic.
pub fn scan(bytes: &[u8], visit: &mut dyn FnMut(Event<'_>)) -> Result<ScanEnd, String> {
    scan_reader(std::io::Cursor::new(bytes), visit)
}

/// Walks the MCAP file that `reader` reads (from its start), calling `visit` for every schema,
/// channel, message and metadata record it can trust. The file is read record by record and a
/// chunk is decompressed straight from it, so that the walk holds one chunk (at most
/// [`MAX_CHUNK_BYTES`] decompressed) and one other record (at most [`MAX_RECORD_BYTES`]) at a
/// time, whatever the file's size; records it does not deliver (indexes, statistics, the
/// summary) are skipped unread.
///
/// # Errors
/// The file does not start with the MCAP magic; `reader` failed (an I/O error, which says the
/// byte it happened at).
pub fn scan_reader<R: Read + Seek>(reader: R, visit: &mut dyn FnMut(Event<'_>)) -> Result<ScanEnd, String> {
    let io = |at: u64, e: std::io::Error| format!("read error at byte {at}: {e}");
    let mut src = Source::new(reader).map_err(|e| io(0, e))?;
    let mut magic = Vec::new();
    match src.read_into(MAGIC.len() as u64, "magic", &mut magic) {
        Ok(()) if magic == MAGIC => {}
        Ok(()) | Err(Fail::Bad(_)) => return Err("not an MCAP file (bad magic)".to_owned()),
        Err(Fail::Io(e)) => return Err(io(0, e)),
    }
    let mut w =
        Walker { schemas: BTreeSet::new(), channels: BTreeSet::new(), visit, end: ScanEnd::default() };
    // The first damage is said, the others counted: a file of many damaged records must not
    // grow the walk's memory.
    let mut damaged = Damage::default();
    let mut seen_header = false;
    // Reused from record to record: the largest record and the largest chunk set the memory.
    let mut body: Vec<u8> = Vec::new();
    let mut chunk: Vec<u8> = Vec::new();
    let stop: Option<String> = loop {
        let at = src.position();
        w.end.bytes_read = at;
        if src.remaining() == 0 {
            break Some(format!("file ends at byte {at} without footer"));
        }
        let framing = (|| -> Result<(u8, u64), Fail> {
            let op = src.u8("record opcode")?;
            let len = src.u64("record length")?;
            src.begin_record(len, "record")?;
            Ok((op, len))
        })();
        let (op, len) = match framing {
            Ok(x) => x,
            Err(Fail::Bad(e)) => break Some(format!("unreadable record at byte {at}: {e}")),
            Err(Fail::Io(e)) => return Err(io(at, e)),
        };
        if !seen_header {
            if op != OP_HEADER {
                break Some(format!("record at byte {at} is not the header"));
            }
            seen_header = true;
        } else if op == OP_FOOTER {
            src.end_record().map_err(|e| io(at, e))?;
            w.end.bytes_read = src.position();
            let rest = src.remaining();
            let closed = rest == MAGIC.len() as u64
                && match src.read_into(rest, "closing magic", &mut magic) {
                    Ok(()) => magic == MAGIC,
                    Err(Fail::Bad(_)) => false,
                    Err(Fail::Io(e)) => return Err(io(at, e)),
                };
            if closed {
                w.end.complete = true;
                break None;
            }
            break Some("footer without closing magic".to_owned());
        } else if op == OP_CHUNK {
            read_chunk(&mut src, at, &mut w, &mut chunk, &mut damaged).map_err(|e| io(at, e))?;
        } else if [OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_METADATA].contains(&op) {
            read_small_record(&mut src, at, (op, len), &mut w, &mut body, &mut damaged)
                .map_err(|e| io(at, e))?;
        }
        // Whatever of the record was not read (all of a skipped one) is sought past.
        src.end_record().map_err(|e| io(at, e))?;
    };
    let mut problems: Vec<String> = stop.into_iter().collect();
    if let Some(first) = damaged.first {
        problems.push(format!("{} damaged record(s) skipped, first: {first}", damaged.count));
    }
    w.end.problem = (!problems.is_empty()).then(|| problems.join("; "));
    Ok(w.end)
}

/// Reads the chunk record whose framing `src` is inside (it began at byte `at` of the file) into `chunk`
/// (reused) and walks its records; a damaged chunk is counted and said in `damaged`, not fatal.
///
/// # Errors
/// An I/O error of the reader.
fn read_chunk<R: Read + Seek>(
    src: &mut Source<R>,
    at: u64,
    w: &mut Walker<'_>,
    chunk: &mut Vec<u8>,
    damaged: &mut Damage,
) -> Result<(), std::io::Error> {
    match chunk_header(src) {
        Ok(h) => {
            let r = src
                .stream(h.records_len, "chunk records")
                .and_then(|z| h.decompress(z, chunk))
                .and_then(|()| w.chunk(chunk).map_err(Fail::Bad));
            match r {
                Ok(()) => w.end.chunks += 1,
                Err(Fail::Bad(e)) => {
                    w.end.damaged_chunks += 1;
                    damaged.push_with(|| format!("chunk at byte {at}: {e}"));
                }
                Err(Fail::Io(e)) => return Err(e),
            }
        }
        Err(Fail::Bad(e)) => damaged.push_with(|| format!("record at byte {at}: {e}")),
        Err(Fail::Io(e)) => return Err(e),
    }
    Ok(())
}

/// Reads a schema, channel, message or metadata record outside chunks (at byte `at`, its opcode
/// and length given) into `body` (reused) and delivers it; one over [`MAX_RECORD_BYTES`] is
/// skipped unread, and a damaged one is said in `damaged`, not fatal.
///
/// # Errors
/// An I/O error of the reader.
fn read_small_record<R: Read + Seek>(
    src: &mut Source<R>,
    at: u64,
    (op, len): (u8, u64),
    w: &mut Walker<'_>,
    body: &mut Vec<u8>,
    damaged: &mut Damage,
) -> Result<(), std::io::Error> {
    if len > MAX_RECORD_BYTES {
        damaged
            .push_with(|| format!("record at byte {at}: {len} bytes (at most {MAX_RECORD_BYTES} accepted)"));
        return Ok(());
    }
    match src.read_into(len, "record", body) {
        Ok(()) => {
            let r = parse_record(op, body).and_then(|rec| w.deliver(rec, false, &mut Pending::default()));
            if let Err(e) = r {
                damaged.push_with(|| format!("record at byte {at}: {e}"));
            }
        }
        Err(Fail::Bad(e)) => damaged.push_with(|| format!("record at byte {at}: {e}")),
        Err(Fail::Io(e)) => return Err(e),
    }
    Ok(())
}
