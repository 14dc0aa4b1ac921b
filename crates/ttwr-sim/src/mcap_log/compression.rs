//! The chunk compression of a log: none, LZ4 or zstd (what [`crate::mcap_write::McapWriter`]
//! applies to each chunk).

use crate::error::SimError;

/// Chunk compression of a log. zstd at [`LogCompression::ZSTD_LEVEL`] is the default: on the
/// 50 s paper-ideal FLDC log (50,001 control messages, 29.2 MB uncompressed) it gives 23.8 MB
/// against LZ4's 21.5 MB, and a logged run with it takes 1.7× the unlogged run against LZ4's
/// 2.7× (the `sim` benchmark on the 2-core dev machine, three runs, 2026-12-15: unlogged
/// 24.4–24.7 ms; on a writer thread, `threaded_*`, none / LZ4 / zstd 32.6–33.4 / 63.6–67.9 /
/// 41.2–42.9 ms; the writer's work alone, `writer_only_*`, 19.0–19.9 / 55.6–56.2 /
/// 34.8–38.3 ms). Each chunk goes to the codec in one
/// call, so what remains is the codec's own speed on the data: zstd at −14 is about twice as
/// fast as LZ4 at its default level. LZ4 decompresses faster, for a reader that cares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LogCompression {
    /// Uncompressed chunks.
    None,
    /// LZ4-compressed chunks.
    Lz4,
    /// zstd-compressed chunks at [`LogCompression::ZSTD_LEVEL`].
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

    /// The zstd level reaches zstd as it is, negative: the chunk of a log of one message is
    /// what zstd makes of the chunk's records at [`LogCompression::ZSTD_LEVEL`], larger than
    /// at level 1 (a wrapped-around or dropped level would not be), and the message reads back
    /// through an independent reader.
    #[test]
    fn the_zstd_level_reaches_zstd_negative() {
        // Doubles of a slowly varying signal, as the control messages hold: compressible, but
        // not trivially.
        let data: Vec<u8> = (0..20_000).flat_map(|i| (f64::from(i) * 1e-3).sin().to_le_bytes()).collect();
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
        assert_eq!(stored, at_level(LogCompression::ZSTD_LEVEL).as_slice());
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
