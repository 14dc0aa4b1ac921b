//! A defensive MCAP reader: walks the records of a file from its start, checks every length
//! against the bytes that remain before it takes (or allocates) anything, and recovers what a
//! file without footer (a killed run) still holds, chunk by chunk.
//!
//! Whatever the bytes, [`scan`] returns: an error for a file that is not MCAP at all, otherwise
//! a [`ScanEnd`] that says whether the file was complete and, if not, why the walk stopped. A
//! chunk is delivered only once all of it decompressed, matched its CRC and parsed; a damaged
//! chunk whose framing is intact is skipped and counted, and the walk goes on after it.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Read;

pub use crate::mcap_format::MAGIC;
use crate::mcap_format::{OP_CHANNEL, OP_CHUNK, OP_FOOTER, OP_HEADER, OP_MESSAGE, OP_METADATA, OP_SCHEMA};

/// The largest decompressed chunk accepted \[bytes\]: far above the 512 KiB chunks of ttwr-sim,
/// far below what could exhaust memory.
pub const MAX_CHUNK_BYTES: u64 = 256 << 20;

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

/// A malformed record: what was wrong.
type Bad = String;

/// A bounds-checked little-endian reader over a byte slice.
struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    fn take(&mut self, n: u64, what: &str) -> Result<&'a [u8], Bad> {
        let rem = self.remaining();
        let n = usize::try_from(n)
            .ok()
            .filter(|&n| n <= rem)
            .ok_or_else(|| format!("{what} claims {n} bytes, {rem} remain"))?;
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], Bad> {
        let s = self.take(N as u64, what)?;
        let mut a = [0; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    fn u8(&mut self, what: &str) -> Result<u8, Bad> {
        Ok(self.array::<1>(what)?[0])
    }

    fn u16(&mut self, what: &str) -> Result<u16, Bad> {
        Ok(u16::from_le_bytes(self.array(what)?))
    }

    fn u32(&mut self, what: &str) -> Result<u32, Bad> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    fn u64(&mut self, what: &str) -> Result<u64, Bad> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }

    fn bytes32(&mut self, what: &str) -> Result<&'a [u8], Bad> {
        let n = self.u32(what)?;
        self.take(u64::from(n), what)
    }

    fn string(&mut self, what: &str) -> Result<String, Bad> {
        let b = self.bytes32(what)?;
        std::str::from_utf8(b).map(str::to_owned).map_err(|_| format!("{what} is not UTF-8"))
    }

    fn map(&mut self, what: &str) -> Result<BTreeMap<String, String>, Bad> {
        let mut inner = Cursor::new(self.bytes32(what)?);
        let mut m = BTreeMap::new();
        while inner.remaining() > 0 {
            let k = inner.string(what)?;
            let v = inner.string(what)?;
            m.insert(k, v);
        }
        Ok(m)
    }

    fn rest(&mut self) -> &'a [u8] {
        let s = &self.buf[self.pos..];
        self.pos = self.buf.len();
        s
    }
}

/// A parsed record of the data section.
enum Record<'a> {
    Schema(Schema),
    Channel(Channel),
    Message(Message<'a>),
    Chunk { uncompressed_size: u64, crc: u32, compression: String, records: &'a [u8] },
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
        OP_CHUNK => {
            let _start = c.u64("chunk start time")?;
            let _end = c.u64("chunk end time")?;
            let uncompressed_size = c.u64("chunk uncompressed size")?;
            let crc = c.u32("chunk crc")?;
            let compression = c.string("chunk compression")?;
            let n = c.u64("chunk records")?;
            let records = c.take(n, "chunk records")?;
            Record::Chunk { uncompressed_size, crc, compression, records }
        }
        OP_METADATA => Record::Metadata(c.string("metadata name")?, c.map("metadata")?),
        OP_FOOTER => Record::Footer,
        _ => Record::Other,
    })
}

/// The decompressed records of a chunk, never larger than its declared size, itself bounded by
/// [`MAX_CHUNK_BYTES`] and, for LZ4, by what it can expand the compressed bytes to.
fn decompress(compression: &str, data: &[u8], size: u64, crc: u32) -> Result<Vec<u8>, Bad> {
    let out = match compression {
        "" => {
            if size != data.len() as u64 {
                return Err(format!("uncompressed chunk of {} bytes declares {size}", data.len()));
            }
            data.to_vec()
        }
        "lz4" => {
            // LZ4 expands at most ~255×; a larger declared size is a lie.
            let capacity = declared_capacity(data, size, 256)?;
            let decoder = lz4::Decoder::new(data).map_err(|e| format!("lz4: {e}"))?;
            read_declared(decoder, "lz4", capacity, size)?
        }
        "zstd" => {
            // A zstd block of 128 KiB can come from a 3-byte RLE block and a frame may repeat
            // them, so the ratio bounds little: the declared size is held to MAX_CHUNK_BYTES.
            let capacity = declared_capacity(data, size, u64::MAX)?;
            let decoder = zstd::stream::read::Decoder::with_buffer(data).map_err(|e| format!("zstd: {e}"))?;
            read_declared(decoder, "zstd", capacity, size)?
        }
        other => return Err(format!("unsupported chunk compression `{other}`")),
    };
    if crc != 0 && crc32fast::hash(&out) != crc {
        return Err("chunk CRC mismatch".to_owned());
    }
    Ok(out)
}

/// The capacity to reserve for a chunk declaring `size` bytes from `data`, refused above
/// `max_ratio` times the compressed size or [`MAX_CHUNK_BYTES`].
fn declared_capacity(data: &[u8], size: u64, max_ratio: u64) -> Result<usize, Bad> {
    let bound = (data.len() as u64).saturating_mul(max_ratio).saturating_add(1024).min(MAX_CHUNK_BYTES);
    if size > bound {
        return Err(format!(
            "chunk declares {size} bytes from {} compressed (at most {bound} accepted)",
            data.len()
        ));
    }
    usize::try_from(size).map_err(|_| "chunk size overflows".to_owned())
}

/// Reads `decoder` (of the `codec`) to its end but never past one byte more than the declared
/// `size`, and checks that it gave exactly `size` bytes.
fn read_declared(decoder: impl Read, codec: &str, capacity: usize, size: u64) -> Result<Vec<u8>, Bad> {
    let mut out = Vec::with_capacity(capacity);
    decoder.take(size.saturating_add(1)).read_to_end(&mut out).map_err(|e| format!("{codec}: {e}"))?;
    if out.len() as u64 != size {
        return Err(format!("chunk decompresses to {} bytes, declares {size}", out.len()));
    }
    Ok(out)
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
            Record::Chunk { .. } => return Err("chunk inside a chunk".to_owned()),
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

/// Walks `bytes` as an MCAP file, calling `visit` for every schema, channel, message and
/// metadata record it can trust.
///
/// # Errors
/// The file does not start with the MCAP magic.
pub fn scan(bytes: &[u8], visit: &mut dyn FnMut(Event<'_>)) -> Result<ScanEnd, String> {
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not an MCAP file (bad magic)".to_owned());
    }
    let mut w =
        Walker { schemas: BTreeSet::new(), channels: BTreeSet::new(), visit, end: ScanEnd::default() };
    let mut c = Cursor::new(&bytes[MAGIC.len()..]);
    let mut damaged: Vec<String> = Vec::new();
    let mut seen_header = false;
    let stop: Option<String> = loop {
        let at = MAGIC.len() + c.pos;
        w.end.bytes_read = at as u64;
        if c.remaining() == 0 {
            break Some(format!("file ends at byte {at} without footer"));
        }
        let framing = (|| -> Result<(u8, &[u8]), Bad> {
            let op = c.u8("record opcode")?;
            let len = c.u64("record length")?;
            Ok((op, c.take(len, "record")?))
        })();
        let (op, body) = match framing {
            Ok(x) => x,
            Err(e) => break Some(format!("unreadable record at byte {at}: {e}")),
        };
        if !seen_header {
            if op != OP_HEADER {
                break Some(format!("record at byte {at} is not the header"));
            }
            seen_header = true;
            continue;
        }
        let rec = match parse_record(op, body) {
            Ok(r) => r,
            Err(e) => {
                damaged.push(format!("record at byte {at}: {e}"));
                continue;
            }
        };
        match rec {
            Record::Footer => {
                w.end.bytes_read = (MAGIC.len() + c.pos) as u64;
                if c.rest() == MAGIC {
                    w.end.complete = true;
                    break None;
                }
                break Some("footer without closing magic".to_owned());
            }
            Record::Chunk { uncompressed_size, crc, compression, records } => {
                let r = decompress(&compression, records, uncompressed_size, crc).and_then(|d| w.chunk(&d));
                match r {
                    Ok(()) => w.end.chunks += 1,
                    Err(e) => {
                        w.end.damaged_chunks += 1;
                        damaged.push(format!("chunk at byte {at}: {e}"));
                    }
                }
            }
            other => {
                if let Err(e) = w.deliver(other, false, &mut Pending::default()) {
                    damaged.push(format!("record at byte {at}: {e}"));
                }
            }
        }
    };
    let mut problems: Vec<String> = stop.into_iter().collect();
    if let Some(first) = damaged.first() {
        problems.push(format!("{} damaged record(s) skipped, first: {first}", damaged.len()));
    }
    w.end.problem = (!problems.is_empty()).then(|| problems.join("; "));
    Ok(w.end)
}
