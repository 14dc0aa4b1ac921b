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
    MAGIC, OP_CHANNEL, OP_HEADER, OP_MESSAGE, OP_METADATA, OP_METADATA_INDEX, OP_SCHEMA,
};

mod bytes;
mod chunk;
mod summary;

use bytes::{channel_body, put_record, put_str, put_string_map, put_u64, schema_body, widen};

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
}
