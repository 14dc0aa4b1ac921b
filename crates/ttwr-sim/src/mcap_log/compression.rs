//! The chunk compression of a log: none, LZ4 or zstd (what [`crate::mcap_write::McapWriter`]
//! applies to each chunk).

use crate::error::SimError;

/// Chunk compression of a log. zstd at [`LogCompression::ZSTD_LEVEL`] (with
/// [`LogCompression::ZSTD_HASH_LOG`]) is the default: on the 50 s paper-ideal FLDC log (50,001
/// control messages, 29.2 MB uncompressed) it gives 24.0 MB against LZ4's 21.5 MB, and a run
/// logged with it to a new file takes 1.27–1.36× the unlogged run against LZ4's 2.23–2.36×
/// (`logging_ratio` benchmark, min over the rounds, seven runs (five for LZ4), 2-core dev
/// machine, 2026-12-15; the writer's work alone, `writer_only_*` of the `sim` benchmark, none / LZ4 /
/// zstd 13.5–15.9 / 51.2–53.5 / 26.3–27.9 ms). Each chunk goes to the codec in one call, so
/// what remains is the codec's own speed on the data: zstd at −14 with its smaller table is
/// about three times as fast as LZ4 at its default level (the codecs alone on those bytes:
/// 12.4 ms, `zstd_codec_50s/hash_log_11`, against 35 ms, `lz4 -b1`). LZ4 decompresses faster, for a reader that cares.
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
    /// The zstd level: −14, one of zstd's negative "fast" levels, chosen for the writer's speed.
    /// Measured on that log (the writer alone / a logged run on a writer thread / size): with
    /// the streaming writer of the mcap crate, before this writer, against a 30.8 ms unlogged
    /// run: −3 60.4 / 71.5 ms / 20.4 MB, −7 47.5 / 59.7 ms / 22.7 MB, −10 38.6 / 49.7 ms /
    /// 23.9 MB, −14 37.4 / 47.8 ms / 23.8 MB, −20 36.5 / 46.4 ms / 24.2 MB, level 1 87.6 /
    /// 98.4 ms / 19.1 MB. With this writer (a build per level), against a 24.3 ms unlogged run: −14 35.5 / 47.1 ms
    /// / 23.8 MB, −30 32.2 / 43.2 ms / 25.3 MB, −100 28.1 / 44.0 ms / 28.0 MB: past −14 the
    /// logged run barely moves and the log grows.
    pub const ZSTD_LEVEL: i32 = -14;

    /// The zstd hash table's size, log2 of its entries: 11 (8 KiB), where the level's own is 13
    /// (32 KiB). The match finder looks the table up as it steps through the chunk (every 15
    /// bytes or more at −14), and a smaller table is likely to stay in the L1 cache beside the
    /// chunk streaming through (a reason not measured; the times are); these messages have few
    /// long matches to lose. Measured on the same 29.2 MB as [`LogCompression::ZSTD_LEVEL`] (the
    /// uncompressed log cut into 512 KiB pieces, so with the indexes a chunk does not hold) at
    /// −14, the codec alone (`zstd_codec_50s/*` of the `sim` benchmark, medians, 2-core dev
    /// machine, 2026-12-15):
    /// hash log 13 15.8 ms / 23.76 MB, 12 13.7 ms / 23.84 MB, 11 12.4 ms / 23.98 MB, 10 12.3 ms
    /// / 24.21 MB, 9 11.9 ms / 24.51 MB. 11 takes a fifth off the codec's time for a file 0.9 %
    /// larger; smaller tables gain little more and cost more size.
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
        let mut w = crate::mcap_write::McapWriter::new(Vec::new(), LogCompression::Zstd, "test")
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
