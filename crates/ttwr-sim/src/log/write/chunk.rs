//! A chunk's way to the file: the open chunk compressed in one call, written as a chunk record
//! with its message indexes, and noted for the summary's chunk index.

use std::io::{self, Write};

use super::bytes::{len_u32, put_record, put_str, put_u16, put_u32, put_u64};
use super::{Codec, McapWriter};
use crate::log::format::{OP_CHUNK, OP_CHUNK_INDEX, OP_MESSAGE_INDEX};

impl<W: Write> McapWriter<W> {
    /// Compresses and writes the open chunk (if any) and its message indexes, and notes its
    /// chunk index for the summary. The chunk's buffers are kept for the next chunk, emptied.
    pub(super) fn finish_chunk(&mut self) -> io::Result<()> {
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
        compress(&mut self.codec, chunk, compressed)?;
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
        let index_start = self.position;
        let offsets = self.write_message_indexes(body)?;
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

    /// Writes the chunk's message indexes (one record per channel with messages in it, in
    /// channel order, assembled in `body`) and returns each one's channel and file offset.
    fn write_message_indexes(&mut self, body: &mut Vec<u8>) -> io::Result<Vec<(u16, u64)>> {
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
        Ok(offsets)
    }
}

/// `chunk` compressed by `codec` into `compressed` (left empty for no compression: the records
/// are then written as they are).
fn compress(codec: &mut Codec, chunk: &[u8], compressed: &mut Vec<u8>) -> io::Result<()> {
    compressed.clear();
    match codec {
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
    Ok(())
}
