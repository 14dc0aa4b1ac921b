//! The constants of the MCAP format (<https://mcap.dev/spec>) that ttwr's reader
//! ([`crate::log::read`]) and writer ([`crate::log::write`]) share: the magic and the record
//! opcodes.

/// The 8 bytes that open and close every MCAP file.
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// Header record: profile and library.
pub const OP_HEADER: u8 = 0x01;
/// Footer record: summary start, summary offset start, summary CRC.
pub const OP_FOOTER: u8 = 0x02;
/// Schema record.
pub const OP_SCHEMA: u8 = 0x03;
/// Channel record.
pub const OP_CHANNEL: u8 = 0x04;
/// Message record.
pub const OP_MESSAGE: u8 = 0x05;
/// Chunk record: compressed records with their time range, size and CRC.
pub const OP_CHUNK: u8 = 0x06;
/// Message index record: a channel's messages in the chunk before it.
pub const OP_MESSAGE_INDEX: u8 = 0x07;
/// Chunk index record (summary).
pub const OP_CHUNK_INDEX: u8 = 0x08;
/// Statistics record (summary).
pub const OP_STATISTICS: u8 = 0x0B;
/// Metadata record.
pub const OP_METADATA: u8 = 0x0C;
/// Metadata index record (summary).
pub const OP_METADATA_INDEX: u8 = 0x0D;
/// Summary offset record: where a group of summary records starts.
pub const OP_SUMMARY_OFFSET: u8 = 0x0E;
/// Data end record: the data section's CRC.
pub const OP_DATA_END: u8 = 0x0F;

/// The largest decompressed chunk accepted \[bytes\]: far above the 512 KiB chunks of ttwr-sim,
/// far below what could exhaust memory. An uncompressed chunk is held to it too.
pub const MAX_CHUNK_BYTES: u64 = 256 << 20;
