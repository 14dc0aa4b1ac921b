//! The chunk compression of a log: none, LZ4 or zstd, and how each maps onto the MCAP writer's
//! options.

use crate::error::SimError;

/// Chunk compression of a log. LZ4 is the default. On the 50 s paper-ideal FLDC log (29.2 MB
/// uncompressed) LZ4 gives 21.5 MB and zstd at [`LogCompression::ZSTD_LEVEL`] 19.2 MB, but the
/// writer thread spends about 1.3× as much CPU time on zstd as on LZ4, and with LZ4 it already
/// takes about as long as the simulation (the `sim` benchmark's `threaded_*` cases): 11 % of
/// size is not worth the slower log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LogCompression {
    /// Uncompressed chunks.
    None,
    /// LZ4-compressed chunks.
    #[default]
    Lz4,
    /// zstd-compressed chunks at [`LogCompression::ZSTD_LEVEL`].
    Zstd,
}

impl LogCompression {
    /// The zstd level: 1, the fastest of the standard levels (the ratio gained by higher levels
    /// on these float-heavy messages is small against their time).
    pub const ZSTD_LEVEL: u32 = 1;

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

    /// `options` set to write chunks with this compression. zstd runs on one thread: the log
    /// already has its own writer thread, and a single-threaded encoder makes the same bytes
    /// on every machine.
    pub(crate) fn apply(self, options: mcap::WriteOptions) -> mcap::WriteOptions {
        match self {
            LogCompression::None => options.compression(None),
            LogCompression::Lz4 => options.compression(Some(mcap::Compression::Lz4)),
            LogCompression::Zstd => options
                .compression(Some(mcap::Compression::Zstd))
                .compression_level(Self::ZSTD_LEVEL)
                .compression_threads(0),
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
}
