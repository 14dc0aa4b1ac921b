//! The end of an MCAP file: the open chunk, the data end record, the summary section (schemas,
//! channels, statistics, chunk and metadata indexes, summary offsets), the footer and the
//! closing magic.

use std::io::{self, Write};

use super::McapWriter;
use super::bytes::{channel_body, len_u32, put_record, put_u16, put_u32, put_u64, schema_body};
use crate::log::format::{
    MAGIC, OP_CHANNEL, OP_CHUNK_INDEX, OP_DATA_END, OP_FOOTER, OP_METADATA_INDEX, OP_SCHEMA, OP_STATISTICS,
    OP_SUMMARY_OFFSET,
};

impl<W: Write> McapWriter<W> {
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
