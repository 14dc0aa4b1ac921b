//! `recover` streams its source: a cut log (and a complete one) rewritten from its file chunk
//! by chunk reads back with the rows of the source, its chunks compressed as the source's, also
//! when the output is the source itself.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use ttwr_sim::log::LogCompression;
use ttwr_sim::log::recover_file;
use ttwr_sim::log::{LogData, read_log, read_log_file};

mod common;
use common::real_log_file;

/// Whether two reads hold the same columns, bit for bit.
fn same_columns(a: &LogData, b: &LogData) -> bool {
    a.fields == b.fields
        && a.columns
            .iter()
            .zip(&b.columns)
            .all(|(x, y)| x.len() == y.len() && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()))
}

#[test]
fn recover_streams_a_cut_log_and_keeps_its_compression() {
    let dir = tempfile::tempdir().unwrap();
    for compression in [LogCompression::Zstd, LogCompression::Lz4, LogCompression::None] {
        let (path, bytes) = real_log_file(dir.path(), 6.0, compression);
        let cut = dir.path().join("cut.mcap");
        std::fs::write(&cut, &bytes[..bytes.len() * 3 / 4]).unwrap();
        let part = read_log_file(&cut).unwrap();
        let out = dir.path().join("cut.recovered.mcap");
        let r = recover_file(&cut, &out).unwrap();
        assert_eq!((r.compression, r.compression_kept), (compression, true));
        assert!(!r.source_complete && r.messages == part.status.messages);
        let fixed_bytes = std::fs::read(&out).unwrap();
        let fixed = read_log(&fixed_bytes).unwrap();
        assert!(fixed.status.complete && same_columns(&fixed, &part), "{compression:?}");
        let summary = mcap::Summary::read(&fixed_bytes).unwrap().unwrap();
        assert!(!summary.chunk_indexes.is_empty());
        let name = if compression == LogCompression::None { "" } else { compression.name() };
        assert!(summary.chunk_indexes.iter().all(|c| c.compression == name), "{compression:?}");
        // Onto itself: the source is streamed while the output goes to a temporary file.
        let r = recover_file(&cut, &cut).unwrap();
        assert_eq!(r.messages, part.status.messages);
        assert!(same_columns(&read_log_file(&cut).unwrap(), &part));
        // A complete log recovers to its own rows.
        let again = recover_file(&path, &out).unwrap();
        assert!(again.source_complete);
        assert!(same_columns(&read_log_file(&out).unwrap(), &read_log(&bytes).unwrap()));
    }
}
