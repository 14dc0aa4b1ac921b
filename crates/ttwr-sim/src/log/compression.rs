//! The chunk compression of a log: none, LZ4 or zstd (what [`crate::log::write::McapWriter`]
//! applies to each chunk).

use crate::error::SimError;

/// Chunk compression of a log. zstd at [`LogCompression::ZSTD_LEVEL`] (with
/// [`LogCompression::ZSTD_HASH_LOG`]) is the default because it is the fastest to write: each
/// chunk goes to the codec in one call, so what a logged run pays is the codec's own speed on
/// the data, and zstd at −14 with its smaller table is about three times as fast as LZ4 on these
/// messages, for a log about 12 % larger than LZ4's. LZ4 decompresses faster, for a reader that
/// cares. The measurements behind the choice: docs/performance.md, "Why the log writer is as it
/// is".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LogCompression {
    /// Uncompressed chunks.
    None,
    /// LZ4-compressed chunks.
    Lz4,
    /// zstd-compressed chunks at [`LogCompression::ZSTD_LEVEL`] with
    /// [`LogCompression::ZSTD_HASH_LOG`].
    #[default]
    Zstd,
}

impl LogCompression {
    /// The zstd level: −14, one of zstd's negative "fast" levels, chosen for the writer's speed:
    /// faster levels barely speed a logged run up and grow the log (the levels measured:
    /// docs/performance.md, "Why the log writer is as it is").
    pub const ZSTD_LEVEL: i32 = -14;

    /// The zstd hash table's size, log2 of its entries: 11 (8 KiB), where the level's own is 13
    /// (32 KiB). The match finder looks the table up as it steps through the chunk (every 15
    /// bytes or more at −14), and a smaller table is likely to stay in the L1 cache beside the
    /// chunk streaming through (a reason not measured; the times are); these messages have few
    /// long matches to lose. 11 takes a fifth off the codec's time for a file 0.9 % larger;
    /// smaller tables gain little more and cost more size (`zstd_codec_50s/*` of the `sim`
    /// benchmark; the table per size: docs/performance.md, "Why the log writer is as it is").
    pub const ZSTD_HASH_LOG: u32 = 11;

    /// A zstd compressor as the log's chunks are compressed with: [`LogCompression::ZSTD_LEVEL`]
    /// and [`LogCompression::ZSTD_HASH_LOG`], one context reused for every chunk.
    ///
    /// # Errors
    /// zstd refused a parameter.
    pub fn zstd_compressor() -> std::io::Result<zstd::bulk::Compressor<'static>> {
        let mut compressor = zstd::bulk::Compressor::new(Self::ZSTD_LEVEL)?;
        compressor.set_parameter(zstd::stream::raw::CParameter::HashLog(Self::ZSTD_HASH_LOG))?;
        Ok(compressor)
    }

    /// The names accepted by `--compression`, in the order of the help text.
    pub const NAMES: [&'static str; 3] = ["none", "lz4", "zstd"];

    /// Its `--compression` name.
    pub fn name(self) -> &'static str {
        match self {
            LogCompression::None => "none",
            LogCompression::Lz4 => "lz4",
            LogCompression::Zstd => "zstd",
        }
    }
}

impl std::str::FromStr for LogCompression {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, SimError> {
        match s {
            "none" => Ok(LogCompression::None),
            "lz4" => Ok(LogCompression::Lz4),
            "zstd" => Ok(LogCompression::Zstd),
            _ => Err(SimError::InvalidArgument {
                option: "--compression".to_owned(),
                reason: format!("`{s}`: expected none, lz4 or zstd"),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_others_are_refused() {
        for name in LogCompression::NAMES {
            let c: LogCompression = name.parse().unwrap_or_else(|e| unreachable!("{name}: {e}"));
            assert_eq!(c.name(), name);
        }
        let e = "brotli".parse::<LogCompression>().err().map(|e| e.to_string());
        assert_eq!(e.as_deref(), Some("invalid --compression: `brotli`: expected none, lz4 or zstd"));
    }

    /// The zstd level reaches zstd as it is, negative, and the hash log with it: the chunk of a
    /// log of one message is what a zstd context set up here, at [`LogCompression::ZSTD_LEVEL`]
    /// with [`LogCompression::ZSTD_HASH_LOG`], makes of the chunk's records (not what the level
    /// alone makes, nor level 1 with that table), smaller than the records and larger than at
    /// level 1 (a wrapped-around or dropped level would not be), and the message reads back
    /// through an independent reader.
    #[test]
    fn the_zstd_level_reaches_zstd_negative() {
        // Doubles drawn from a thousand values (a xorshift stream), as large as a log's chunk:
        // they compress, and their matches lie far apart and everywhere, so that the size of
        // zstd's table changes what it finds. (A slowly varying signal does not compress at
        // −14 at all: zstd stores it raw, whatever its table.)
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let data: Vec<u8> = (0..80_000)
            .flat_map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                ((state % 1000) as f64 * 1e-3).to_le_bytes()
            })
            .collect();
        let mut w = crate::log::write::McapWriter::new(Vec::new(), LogCompression::Zstd, "test")
            .unwrap_or_else(|e| unreachable!("{e}"));
        let ch = w
            .add_channel(0, "/x", "raw", &std::collections::BTreeMap::new())
            .unwrap_or_else(|e| unreachable!("{e}"));
        w.message(ch, 0, 0, &data).unwrap_or_else(|e| unreachable!("{e}"));
        let log = w.finish().unwrap_or_else(|e| unreachable!("{e}"));
        let summary = mcap::Summary::read(&log).ok().flatten().unwrap_or_else(|| unreachable!("no summary"));
        let [chunk] = summary.chunk_indexes.as_slice() else { unreachable!("one chunk") };
        assert_eq!(chunk.compression, "zstd");
        let end = (chunk.chunk_start_offset + chunk.chunk_length) as usize;
        let stored = log.get(end - chunk.compressed_size as usize..end).unwrap_or_default();
        let records = zstd::bulk::decompress(stored, chunk.uncompressed_size as usize).unwrap_or_default();
        assert_eq!(records.len() as u64, chunk.uncompressed_size);
        let at_level = |level| zstd::bulk::compress(&records, level).unwrap_or_default();
        let with_table = |level| {
            let mut c = zstd::bulk::Compressor::new(level).unwrap_or_else(|e| unreachable!("{e}"));
            c.set_parameter(zstd::stream::raw::CParameter::HashLog(LogCompression::ZSTD_HASH_LOG))
                .unwrap_or_else(|e| unreachable!("{e}"));
            c.compress(&records).unwrap_or_default()
        };
        assert!(stored == with_table(LogCompression::ZSTD_LEVEL).as_slice(), "not the level with the table");
        assert!(stored.len() < records.len(), "the records were stored, not compressed");
        // The hash log reaches zstd too: at the level alone (its own table) the bytes differ.
        assert!(stored != at_level(LogCompression::ZSTD_LEVEL).as_slice(), "the hash log made no difference");
        assert!(stored != with_table(1).as_slice(), "level 1 with the table makes the same bytes");
        assert!(
            stored.len() > at_level(1).len(),
            "level {}: {} bytes, level 1: {}",
            LogCompression::ZSTD_LEVEL,
            stored.len(),
            at_level(1).len()
        );
        let messages = mcap::MessageStream::new(&log).unwrap_or_else(|e| unreachable!("{e}"));
        let back: Vec<_> = messages
            .map(|m| m.map(|m| m.data.into_owned()))
            .collect::<Result<_, _>>()
            .unwrap_or_else(|e| unreachable!("{e}"));
        assert_eq!(back, [data]);
    }
}
