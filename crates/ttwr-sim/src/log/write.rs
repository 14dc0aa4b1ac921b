//! The MCAP writer of every ttwr log (the single-trailer and N-trailer runs, `ttwr-sim
//! recover`): records go into an in-memory chunk, which is compressed in one call and written
//! whole with its message indexes when it reaches its target size; the summary section (schemas,
//! channels, statistics, chunk and metadata indexes, summary offsets) and the footer close the
//! file. The counterpart of [`crate::log::scan`].
//!
//! Why not the `mcap` crate's writer: it passes every message through four layered writers
//! (a CRC writer, a streaming compressor, a second CRC writer, the chunk sink), each call a few
//! bytes long, and feeds zstd in pieces, which then compresses from its window buffer. Here a
//! message is written straight into the chunk (its encoder appends to the chunk's buffer), and
//! a chunk's bytes are compressed, checksummed and written once each, which takes a sixth to a
//! fifth off the writer's work. Chunks are 512 KiB: larger ones made a logged run slower with
//! the simulation on the other core (the measurements: docs/performance.md, "Why the log
//! writer is as it is").
//!
//! The layout follows the MCAP specification (<https://mcap.dev/spec>): magic, header, schema
//! and channel records in the data section before the first message that uses them, chunks each
//! followed by their message indexes, metadata records between chunks, data end with the data
//! section's CRC-32 (from the leading magic to the data end record), then the summary and the
//! footer with the summary's CRC-32 (from the summary's start to the footer's summary offset).

use std::collections::BTreeMap;
use std::io::{self, Write};

use crate::log::compression::LogCompression;
use crate::log::format::{
    MAGIC, OP_CHANNEL, OP_CHUNK, OP_CHUNK_INDEX, OP_DATA_END, OP_FOOTER, OP_HEADER, OP_MESSAGE,
    OP_MESSAGE_INDEX, OP_METADATA, OP_METADATA_INDEX, OP_SCHEMA, OP_STATISTICS, OP_SUMMARY_OFFSET,
};

/// Bytes of a message record before its data: opcode, length, channel, sequence, log and
/// publish time.
const MESSAGE_PREFIX: usize = 1 + 8 + 2 + 4 + 8 + 8;

/// The chunk size at which a chunk is finished: its uncompressed records \[bytes\].
pub const CHUNK_BYTES: usize = 512 << 10;

/// Where a writer also hands every channel and message it writes, as written: the one way a
/// second consumer (the live view, [`crate::live`]) sees the log's very schemas and bytes,
/// without encoding anything again. Calls come in the file's order, on the writer's thread; a
/// tee cannot fail the log (it has no error to return), so whatever it does, the file is the
/// same with or without it.
pub trait MessageTee: Send {
    /// A channel was added: its id in the log, topic, message encoding, and its schema (name,
    /// encoding, data) unless it has none.
    fn channel(&mut self, id: u16, topic: &str, message_encoding: &str, schema: Option<TeeSchema<'_>>);
    /// A message of channel `channel` was written with this log time \[ns\] and these bytes.
    fn message(&mut self, channel: u16, log_time_ns: u64, data: &[u8]);
}

/// A channel's schema as a [`MessageTee`] is given it.
#[derive(Debug, Clone, Copy)]
pub struct TeeSchema<'a> {
    /// The schema's name, e.g. `ttwr.ControlLoop`.
    pub name: &'a str,
    /// Its encoding, e.g. `protobuf` or `jsonschema`.
    pub encoding: &'a str,
    /// Its data (a descriptor set, a JSON schema).
    pub data: &'a [u8],
}

/// A schema as the summary repeats it.
struct Schema {
    name: String,
    encoding: String,
    data: Vec<u8>,
}

/// A channel as the summary repeats it, with its messages of the open chunk.
struct Channel {
    schema_id: u16,
    topic: String,
    message_encoding: String,
    metadata: BTreeMap<String, String>,
    /// Messages written on the channel.
    messages: u64,
    /// (log time, offset in the open chunk's records) of each of its messages there.
    index: Vec<(u64, u64)>,
}

/// How a chunk's records are compressed.
enum Codec {
    None,
    Lz4,
    /// One compression context for every chunk of the file.
    Zstd(Box<zstd::bulk::Compressor<'static>>),
}

/// An MCAP file being written to `W`. Every record is written in order; nothing is sought back,
/// so `W` needs only [`Write`]. [`McapWriter::finish`] ends the file; a writer dropped without
/// it leaves a file without summary and footer, which [`crate::log::scan`] reads as far as its
/// last whole chunk (and `ttwr-sim recover` rewrites). After an error of the output or the codec
/// every call is refused: the bytes written and the writer's counts may no longer agree, and a
/// file finished from there would misstate what it holds. An id or a field that is refused
/// (an unknown channel, a string over 4 GiB) writes nothing and leaves the writer usable.
pub struct McapWriter<W: Write> {
    out: W,
    /// Bytes written to `out`.
    position: u64,
    data_crc: crc32fast::Hasher,
    codec: Codec,
    compression_name: &'static str,
    /// The open chunk's records, uncompressed.
    chunk: Vec<u8>,
    /// (first, last) log time in the open chunk.
    chunk_times: Option<(u64, u64)>,
    /// The compressed bytes of the chunk being written, reused.
    compressed: Vec<u8>,
    /// Schema `id` at `id − 1`.
    schemas: Vec<Schema>,
    /// Channel `id` at `id`.
    channels: Vec<Channel>,
    /// (first, last) log time of the file.
    times: Option<(u64, u64)>,
    /// The summary's chunk index records, encoded as they were made.
    chunk_indexes: Vec<u8>,
    chunk_count: u32,
    /// The summary's metadata index records, encoded as they were made.
    metadata_indexes: Vec<u8>,
    metadata_count: u32,
    /// A record's body while it is built.
    body: Vec<u8>,
    /// An output or codec error happened: the bytes written and the state no longer agree, so
    /// every later call is refused rather than finishing a file that would misstate its content.
    failed: bool,
    /// Also given every channel and message ([`McapWriter::set_tee`]); none for a plain log.
    tee: Option<Box<dyn MessageTee>>,
}

fn put_u16(b: &mut Vec<u8>, v: u16) {
    b.extend_from_slice(&v.to_le_bytes());
}
fn put_u32(b: &mut Vec<u8>, v: u32) {
    b.extend_from_slice(&v.to_le_bytes());
}
fn put_u64(b: &mut Vec<u8>, v: u64) {
    b.extend_from_slice(&v.to_le_bytes());
}

/// A length as MCAP's u32 prefix; a longer field is an error, not a wrapped length.
fn len_u32(len: usize, what: &str) -> io::Result<u32> {
    u32::try_from(len).map_err(|_| {
        io::Error::new(io::ErrorKind::InvalidInput, format!("MCAP {what} of {len} bytes exceeds 4 GiB"))
    })
}

fn put_str(b: &mut Vec<u8>, s: &str) -> io::Result<()> {
    put_u32(b, len_u32(s.len(), "string")?);
    b.extend_from_slice(s.as_bytes());
    Ok(())
}

/// A `map<string, string>`: its byte length, then key and value of each entry in key order.
fn put_string_map(b: &mut Vec<u8>, map: &BTreeMap<String, String>) -> io::Result<()> {
    let bytes: usize = map.iter().map(|(k, v)| 8 + k.len() + v.len()).sum();
    put_u32(b, len_u32(bytes, "map")?);
    for (k, v) in map {
        put_str(b, k)?;
        put_str(b, v)?;
    }
    Ok(())
}

fn widen((first, last): (u64, u64), t: u64) -> (u64, u64) {
    (first.min(t), last.max(t))
}

impl<W: Write> McapWriter<W> {
    /// Starts a file on `out`: the magic and the header (profile empty, library `library`).
    ///
    /// # Errors
    /// I/O errors.
    pub fn new(out: W, compression: LogCompression, library: &str) -> io::Result<Self> {
        let (codec, compression_name) = match compression {
            LogCompression::None => (Codec::None, ""),
            LogCompression::Lz4 => (Codec::Lz4, "lz4"),
            LogCompression::Zstd => (Codec::Zstd(Box::new(LogCompression::zstd_compressor()?)), "zstd"),
        };
        let mut w = Self {
            out,
            position: 0,
            data_crc: crc32fast::Hasher::new(),
            codec,
            compression_name,
            chunk: Vec::new(),
            chunk_times: None,
            compressed: Vec::new(),
            schemas: Vec::new(),
            channels: Vec::new(),
            times: None,
            chunk_indexes: Vec::new(),
            chunk_count: 0,
            metadata_indexes: Vec::new(),
            metadata_count: 0,
            body: Vec::new(),
            failed: false,
            tee: None,
        };
        w.emit(MAGIC)?;
        let mut body = std::mem::take(&mut w.body);
        body.clear();
        put_str(&mut body, "")?;
        put_str(&mut body, library)?;
        let written = w.emit_record(OP_HEADER, &body);
        w.body = body;
        written.map(|()| w)
    }

    /// Writes `bytes` to the data section.
    fn emit(&mut self, bytes: &[u8]) -> io::Result<()> {
        if let Err(e) = self.out.write_all(bytes) {
            self.failed = true;
            return Err(e);
        }
        self.data_crc.update(bytes);
        self.position += bytes.len() as u64;
        Ok(())
    }

    /// Writes a record (opcode, length, `body`) to the data section.
    fn emit_record(&mut self, op: u8, body: &[u8]) -> io::Result<()> {
        let mut head = [0u8; 9];
        head[0] = op;
        head[1..].copy_from_slice(&(body.len() as u64).to_le_bytes());
        self.emit(&head)?;
        self.emit(body)
    }

    /// An error if an earlier call failed on the output or the codec.
    fn usable(&self) -> io::Result<()> {
        if self.failed {
            return Err(io::Error::other("the MCAP writer failed earlier: the file cannot be continued"));
        }
        Ok(())
    }

    /// Runs `step`, marking the writer failed if it fails.
    fn guarded<T>(&mut self, step: impl FnOnce(&mut Self) -> io::Result<T>) -> io::Result<T> {
        self.usable()?;
        let result = step(self);
        if result.is_err() {
            self.failed = true;
        }
        result
    }

    /// Writes a record of the data section outside any chunk (the open one is finished first,
    /// so that records stay in file order); where it starts. `fill` builds its body before
    /// anything is written: a field it refuses (too long for MCAP) leaves the writer usable.
    fn write_data_record(
        &mut self,
        op: u8,
        fill: impl FnOnce(&mut Vec<u8>) -> io::Result<()>,
    ) -> io::Result<u64> {
        self.usable()?;
        let mut body = std::mem::take(&mut self.body);
        body.clear();
        let written = fill(&mut body).and_then(|()| {
            self.guarded(|w| {
                w.finish_chunk()?;
                let at = w.position;
                w.emit_record(op, &body).map(|()| at)
            })
        });
        self.body = body;
        written
    }

    /// Hands every channel added and every message written from now on to `tee` too. Set it
    /// before the first channel: a tee set later does not hear of the channels before it.
    pub fn set_tee(&mut self, tee: Box<dyn MessageTee>) {
        self.tee = Some(tee);
    }

    /// Adds a schema and writes its record; its id (1, 2, …).
    ///
    /// # Errors
    /// I/O errors; more than 65,535 schemas.
    pub fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> io::Result<u16> {
        self.usable()?;
        let id = u16::try_from(self.schemas.len() + 1)
            .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "more than 65,535 MCAP schemas"))?;
        let schema = Schema { name: name.to_owned(), encoding: encoding.to_owned(), data: data.to_vec() };
        self.write_data_record(OP_SCHEMA, |b| schema_body(b, id, &schema))?;
        self.schemas.push(schema);
        Ok(id)
    }

    /// Adds a channel on schema `schema_id` (0: none) and writes its record; its id (0, 1, …).
    ///
    /// # Errors
    /// I/O errors; an unknown schema; more than 65,536 channels.
    pub fn add_channel(
        &mut self,
        schema_id: u16,
        topic: &str,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> io::Result<u16> {
        self.usable()?;
        if usize::from(schema_id) > self.schemas.len() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("unknown MCAP schema {schema_id}"),
            ));
        }
        let id = u16::try_from(self.channels.len())
            .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "more than 65,536 MCAP channels"))?;
        let channel = Channel {
            schema_id,
            topic: topic.to_owned(),
            message_encoding: message_encoding.to_owned(),
            metadata: metadata.clone(),
            messages: 0,
            index: Vec::new(),
        };
        self.write_data_record(OP_CHANNEL, |b| channel_body(b, id, &channel))?;
        if let Some(tee) = self.tee.as_mut() {
            let schema = usize::from(schema_id).checked_sub(1).and_then(|i| self.schemas.get(i));
            let schema = schema.map(|s| TeeSchema { name: &s.name, encoding: &s.encoding, data: &s.data });
            tee.channel(id, topic, message_encoding, schema);
        }
        self.channels.push(channel);
        Ok(id)
    }

    /// Writes a message with these bytes.
    ///
    /// # Errors
    /// As [`McapWriter::message_with`].
    pub fn message(&mut self, channel: u16, sequence: u32, log_time: u64, data: &[u8]) -> io::Result<()> {
        self.message_with(channel, sequence, log_time, log_time, |out| out.extend_from_slice(data))
    }

    /// Writes a message whose data `encode` appends to the buffer it is given (the open chunk:
    /// no copy of the message is made).
    ///
    /// # Errors
    /// An unknown channel; I/O errors of a chunk that this message completes.
    pub fn message_with(
        &mut self,
        channel: u16,
        sequence: u32,
        log_time: u64,
        publish_time: u64,
        encode: impl FnOnce(&mut Vec<u8>),
    ) -> io::Result<()> {
        self.usable()?;
        let Some(ch) = self.channels.get_mut(usize::from(channel)) else {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("unknown MCAP channel {channel}"),
            ));
        };
        if self.chunk.capacity() == 0 {
            // A chunk holds one message more than its target: its last one crosses it.
            self.chunk.reserve(CHUNK_BYTES + (64 << 10));
        }
        let start = self.chunk.len();
        let mut prefix = [0u8; MESSAGE_PREFIX];
        prefix[0] = OP_MESSAGE;
        prefix[9..11].copy_from_slice(&channel.to_le_bytes());
        prefix[11..15].copy_from_slice(&sequence.to_le_bytes());
        prefix[15..23].copy_from_slice(&log_time.to_le_bytes());
        prefix[23..31].copy_from_slice(&publish_time.to_le_bytes());
        self.chunk.extend_from_slice(&prefix);
        encode(&mut self.chunk);
        let Some(len) = self.chunk.len().checked_sub(start + 9) else {
            // The encoder cut into the chunk: the messages before this one are damaged.
            self.failed = true;
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "an MCAP message encoder removed bytes of the chunk",
            ));
        };
        let len = len as u64;
        if let Some(slot) = self.chunk.get_mut(start + 1..start + 9) {
            slot.copy_from_slice(&len.to_le_bytes());
        }
        if let Some(tee) = self.tee.as_mut()
            && let Some(data) = self.chunk.get(start + MESSAGE_PREFIX..)
        {
            tee.message(channel, log_time, data);
        }
        ch.messages += 1;
        ch.index.push((log_time, start as u64));
        self.chunk_times = Some(self.chunk_times.map_or((log_time, log_time), |b| widen(b, log_time)));
        self.times = Some(self.times.map_or((log_time, log_time), |b| widen(b, log_time)));
        if self.chunk.len() >= CHUNK_BYTES { self.guarded(Self::finish_chunk) } else { Ok(()) }
    }

    /// Compresses and writes the open chunk (if any) and its message indexes, and notes its
    /// chunk index for the summary. The chunk's buffers are kept for the next chunk, emptied.
    fn finish_chunk(&mut self) -> io::Result<()> {
        let Some((start_time, end_time)) = self.chunk_times.take() else { return Ok(()) };
        let chunk = std::mem::take(&mut self.chunk);
        let mut compressed = std::mem::take(&mut self.compressed);
        let mut body = std::mem::take(&mut self.body);
        let written = self.write_chunk(&chunk, (start_time, end_time), &mut compressed, &mut body);
        self.chunk = chunk;
        self.chunk.clear();
        self.compressed = compressed;
        self.body = body;
        for ch in &mut self.channels {
            ch.index.clear();
        }
        written
    }

    /// Writes `chunk` (records spanning `times`) as a chunk record, compressed through
    /// `compressed`, then its message indexes, and notes its chunk index.
    fn write_chunk(
        &mut self,
        chunk: &[u8],
        (start_time, end_time): (u64, u64),
        compressed: &mut Vec<u8>,
        body: &mut Vec<u8>,
    ) -> io::Result<()> {
        let uncompressed_crc = crc32fast::hash(chunk);
        compressed.clear();
        match &mut self.codec {
            Codec::None => {}
            Codec::Lz4 => {
                // No block or content checksum: the chunk's CRC covers its records.
                let mut encoder = lz4::EncoderBuilder::new()
                    .block_checksum(lz4::liblz4::BlockChecksum::NoBlockChecksum)
                    .checksum(lz4::ContentChecksum::NoChecksum)
                    .block_mode(lz4::BlockMode::Independent)
                    .block_size(lz4::BlockSize::Max1MB)
                    .build(std::mem::take(compressed))?;
                encoder.write_all(chunk)?;
                let (out, finished) = encoder.finish();
                finished?;
                *compressed = out;
            }
            Codec::Zstd(zstd) => {
                compressed.reserve(zstd::zstd_safe::compress_bound(chunk.len()));
                zstd.compress_to_buffer(chunk, compressed)?;
            }
        }
        let records: &[u8] = if matches!(self.codec, Codec::None) { chunk } else { compressed };
        let chunk_start = self.position;
        body.clear();
        put_u64(body, start_time);
        put_u64(body, end_time);
        put_u64(body, chunk.len() as u64);
        put_u32(body, uncompressed_crc);
        put_str(body, self.compression_name)?;
        put_u64(body, records.len() as u64);
        let mut head = [0u8; 9];
        head[0] = OP_CHUNK;
        head[1..].copy_from_slice(&((body.len() + records.len()) as u64).to_le_bytes());
        self.emit(&head)?;
        self.emit(body)?;
        self.emit(records)?;
        let chunk_length = self.position - chunk_start;
        // The message indexes, one record per channel with messages here, in channel order.
        let index_start = self.position;
        let mut offsets: Vec<(u16, u64)> = Vec::new();
        body.clear();
        for (id, ch) in self.channels.iter().enumerate().filter(|(_, c)| !c.index.is_empty()) {
            offsets.push((id as u16, index_start + body.len() as u64));
            put_record(body, OP_MESSAGE_INDEX, |b| {
                put_u16(b, id as u16);
                put_u32(b, len_u32(ch.index.len() * 16, "message index")?);
                for &(t, offset) in &ch.index {
                    put_u64(b, t);
                    put_u64(b, offset);
                }
                Ok(())
            })?;
        }
        self.emit(body)?;
        let index_length = self.position - index_start;
        put_record(&mut self.chunk_indexes, OP_CHUNK_INDEX, |ix| {
            put_u64(ix, start_time);
            put_u64(ix, end_time);
            put_u64(ix, chunk_start);
            put_u64(ix, chunk_length);
            put_u32(ix, len_u32(offsets.len() * 10, "chunk index")?);
            for &(id, offset) in &offsets {
                put_u16(ix, id);
                put_u64(ix, offset);
            }
            put_u64(ix, index_length);
            put_str(ix, self.compression_name)?;
            put_u64(ix, records.len() as u64);
            put_u64(ix, chunk.len() as u64);
            Ok(())
        })?;
        self.chunk_count += 1;
        Ok(())
    }

    /// Writes a metadata record (after the open chunk, which it finishes).
    ///
    /// # Errors
    /// I/O errors.
    pub fn write_metadata(&mut self, name: &str, metadata: &BTreeMap<String, String>) -> io::Result<()> {
        let offset = self.write_data_record(OP_METADATA, |b| {
            put_str(b, name)?;
            put_string_map(b, metadata)
        })?;
        let length = self.position - offset;
        put_record(&mut self.metadata_indexes, OP_METADATA_INDEX, |ix| {
            put_u64(ix, offset);
            put_u64(ix, length);
            put_str(ix, name)
        })?;
        self.metadata_count += 1;
        Ok(())
    }

    /// Finishes the file: the open chunk, the data end record, the summary, the footer and the
    /// closing magic; flushes `W` and hands it back.
    ///
    /// # Errors
    /// I/O errors.
    pub fn finish(mut self) -> io::Result<W> {
        self.usable()?;
        self.finish_chunk()?;
        let data_crc = std::mem::take(&mut self.data_crc).finalize();
        self.emit_record(OP_DATA_END, &data_crc.to_le_bytes())?;
        let summary_start = self.position;
        let mut summary = Vec::new();
        let mut groups: Vec<(u8, u64, u64)> = Vec::new();
        let mut group = |summary: &mut Vec<u8>, op: u8, from: usize| {
            if summary.len() > from {
                groups.push((op, summary_start + from as u64, (summary.len() - from) as u64));
            }
        };
        let from = summary.len();
        for (i, schema) in self.schemas.iter().enumerate() {
            put_record(&mut summary, OP_SCHEMA, |b| schema_body(b, i as u16 + 1, schema))?;
        }
        group(&mut summary, OP_SCHEMA, from);
        let from = summary.len();
        for (i, channel) in self.channels.iter().enumerate() {
            put_record(&mut summary, OP_CHANNEL, |b| channel_body(b, i as u16, channel))?;
        }
        group(&mut summary, OP_CHANNEL, from);
        let from = summary.len();
        let (first, last) = self.times.unwrap_or((0, 0));
        let counted: Vec<(u16, u64)> = self
            .channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.messages > 0)
            .map(|(i, c)| (i as u16, c.messages))
            .collect();
        put_record(&mut summary, OP_STATISTICS, |b| {
            put_u64(b, self.channels.iter().map(|c| c.messages).sum());
            put_u16(b, self.schemas.len() as u16);
            put_u32(b, self.channels.len() as u32);
            put_u32(b, 0); // attachments
            put_u32(b, self.metadata_count);
            put_u32(b, self.chunk_count);
            put_u64(b, first);
            put_u64(b, last);
            put_u32(b, len_u32(counted.len() * 10, "statistics")?);
            for &(id, n) in &counted {
                put_u16(b, id);
                put_u64(b, n);
            }
            Ok(())
        })?;
        group(&mut summary, OP_STATISTICS, from);
        let from = summary.len();
        summary.extend_from_slice(&self.chunk_indexes);
        group(&mut summary, OP_CHUNK_INDEX, from);
        let from = summary.len();
        summary.extend_from_slice(&self.metadata_indexes);
        group(&mut summary, OP_METADATA_INDEX, from);
        let summary_offset_start = summary_start + summary.len() as u64;
        for (op, start, length) in groups {
            put_record(&mut summary, OP_SUMMARY_OFFSET, |b| {
                b.push(op);
                put_u64(b, start);
                put_u64(b, length);
                Ok(())
            })?;
        }
        summary.push(OP_FOOTER);
        put_u64(&mut summary, 20);
        put_u64(&mut summary, summary_start);
        put_u64(&mut summary, summary_offset_start);
        // The summary's CRC covers it up to the footer's own CRC field.
        let summary_crc = crc32fast::hash(&summary);
        put_u32(&mut summary, summary_crc);
        summary.extend_from_slice(MAGIC);
        self.out.write_all(&summary)?;
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Appends a record to `out`: its opcode, its length, and the body that `fill` appends. A
/// body that `fill` refuses leaves `out` as it was.
fn put_record(
    out: &mut Vec<u8>,
    op: u8,
    fill: impl FnOnce(&mut Vec<u8>) -> io::Result<()>,
) -> io::Result<()> {
    let at = out.len();
    out.push(op);
    put_u64(out, 0);
    if let Err(e) = fill(out) {
        out.truncate(at);
        return Err(e);
    }
    let len = (out.len() - at - 9) as u64;
    if let Some(slot) = out.get_mut(at + 1..at + 9) {
        slot.copy_from_slice(&len.to_le_bytes());
    }
    Ok(())
}

/// Appends a schema record's body.
fn schema_body(body: &mut Vec<u8>, id: u16, s: &Schema) -> io::Result<()> {
    put_u16(body, id);
    put_str(body, &s.name)?;
    put_str(body, &s.encoding)?;
    put_u32(body, len_u32(s.data.len(), "schema")?);
    body.extend_from_slice(&s.data);
    Ok(())
}

/// Appends a channel record's body.
fn channel_body(body: &mut Vec<u8>, id: u16, c: &Channel) -> io::Result<()> {
    put_u16(body, id);
    put_u16(body, c.schema_id);
    put_str(body, &c.topic)?;
    put_str(body, &c.message_encoding)?;
    put_string_map(body, &c.metadata)
}
