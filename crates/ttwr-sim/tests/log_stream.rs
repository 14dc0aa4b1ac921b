//! The streaming reader (a log read from its file chunk by chunk) against readers that hold
//! the whole file: the `mcap` crate's, which shares no code with it, and ttwr's own over the
//! file's bytes in memory; the columns and `record_every` of a read are slices of a full read;
//! damaged bytes read from a file fail as they do in memory.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ttwr_sim::log::CONTROL_TOPIC;
use ttwr_sim::log::LogCompression;
use ttwr_sim::log::{CONTROL_FIELDS, decode_control_message};
use ttwr_sim::log::{LogData, ReadOptions, read_log, read_log_file, read_log_file_with};

mod common;
use common::real_log_file;

const COMPRESSIONS: [LogCompression; 3] = [LogCompression::Zstd, LogCompression::Lz4, LogCompression::None];

/// The control rows of a complete log as the `mcap` crate reads them, field by field.
fn independent_rows(bytes: &[u8]) -> Vec<[f64; CONTROL_FIELDS.len()]> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == CONTROL_TOPIC)
        .map(|m| decode_control_message(&m.data).unwrap())
        .collect()
}

/// Whether two reads hold the same fields and the same values, bit for bit.
fn same_columns(a: &LogData, b: &LogData) -> bool {
    a.fields == b.fields
        && a.columns.len() == b.columns.len()
        && a.columns
            .iter()
            .zip(&b.columns)
            .all(|(x, y)| x.len() == y.len() && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()))
}

#[test]
fn a_log_streamed_from_its_file_has_the_rows_of_whole_file_readers() {
    let dir = tempfile::tempdir().unwrap();
    for compression in COMPRESSIONS {
        let (path, bytes) = real_log_file(dir.path(), 6.0, compression);
        let streamed = read_log_file(&path).unwrap();
        assert!(streamed.status.complete && !streamed.status.truncated(), "{:?}", streamed.status);
        assert!(streamed.status.chunks >= 2, "the test needs several chunks: {:?}", streamed.status);
        assert_eq!(streamed.fields, CONTROL_FIELDS);
        let rows = independent_rows(&bytes);
        assert_eq!(rows.len(), 6_001);
        assert_eq!(streamed.status.rows, rows.len() as u64);
        assert_eq!(streamed.status.rows_logged, rows.len() as u64);
        for (i, column) in streamed.columns.iter().enumerate() {
            assert!(
                column.iter().zip(&rows).all(|(x, row)| x.to_bits() == row[i].to_bits()),
                "{compression:?}: column {} differs from the mcap crate's",
                CONTROL_FIELDS[i]
            );
        }
        let in_memory = read_log(&bytes).unwrap();
        assert!(same_columns(&streamed, &in_memory), "{compression:?}");
        assert_eq!(streamed.status, in_memory.status);
        assert_eq!(streamed.metadata, in_memory.metadata);
    }
}

#[test]
fn a_cut_log_streamed_from_its_file_reads_as_its_bytes_do() {
    let dir = tempfile::tempdir().unwrap();
    for compression in COMPRESSIONS {
        let (_, bytes) = real_log_file(dir.path(), 6.0, compression);
        let full = read_log(&bytes).unwrap();
        let cut_path = dir.path().join("cut.mcap");
        let mut recovered = 0;
        // Cuts inside the header, inside the first chunk, between chunks, in the summary.
        for cut in [9, 100, bytes.len() / 5, bytes.len() / 2, bytes.len() * 9 / 10, bytes.len() - 9] {
            std::fs::write(&cut_path, &bytes[..cut]).unwrap();
            let streamed = read_log_file(&cut_path);
            let in_memory = read_log(&bytes[..cut]);
            match (streamed, in_memory) {
                (Ok(s), Ok(m)) => {
                    assert!(same_columns(&s, &m) && s.status == m.status, "{compression:?} cut {cut}");
                    assert!(s.status.truncated(), "{compression:?} cut {cut}");
                    let prefix = s.columns.iter().zip(&full.columns).all(|(p, f)| {
                        p.len() <= f.len() && p.iter().zip(f).all(|(a, b)| a.to_bits() == b.to_bits())
                    });
                    assert!(prefix, "{compression:?} cut {cut}: not a prefix of the full read");
                    recovered += s.status.rows;
                }
                (Err(s), Err(m)) => assert!(s.ends_with(&m) && s.contains("cut.mcap"), "{s} / {m}"),
                (s, m) => panic!("{compression:?} cut {cut}: streamed {s:?}, in memory {m:?}"),
            }
        }
        assert!(recovered > 0, "{compression:?}: no cut recovered a row");
    }
}

#[test]
fn columns_and_record_every_are_slices_of_the_full_read() {
    let dir = tempfile::tempdir().unwrap();
    let (path, bytes) = real_log_file(dir.path(), 6.0, LogCompression::Zstd);
    let full = read_log_file(&path).unwrap();
    let column = |d: &LogData, name: &str| {
        let i = d.fields.iter().position(|f| *f == name).unwrap();
        d.columns[i].clone()
    };
    let cut_path = dir.path().join("cut.mcap");
    std::fs::write(&cut_path, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let cut_full = read_log_file(&cut_path).unwrap();
    for (file, whole) in [(&path, &full), (&cut_path, &cut_full)] {
        for every in [1, 2, 7, 1000, 1_000_000] {
            let options = ReadOptions::default()
                .with_columns(&["tau_r", "t", "y", "t"])
                .unwrap()
                .with_record_every(every);
            let some = read_log_file_with(file, &options.unwrap()).unwrap();
            assert_eq!(some.fields, ["t", "y", "tau_r"]);
            let n = whole.status.rows;
            assert_eq!(some.status.rows, n.div_ceil(every), "record_every {every}");
            assert_eq!(some.status.rows_logged, n);
            assert_eq!(
                (some.status.chunks, some.status.messages),
                (whole.status.chunks, whole.status.messages)
            );
            for name in ["t", "y", "tau_r"] {
                let sliced: Vec<u64> =
                    column(whole, name).iter().step_by(every as usize).map(|x| x.to_bits()).collect();
                let got: Vec<u64> = column(&some, name).iter().map(|x| x.to_bits()).collect();
                assert_eq!(got, sliced, "{name} every {every}");
            }
        }
    }
    // No column at all still counts the rows.
    let none = read_log_file_with(&path, &ReadOptions::default().with_columns::<&str>(&[]).unwrap()).unwrap();
    assert!(none.columns.is_empty() && none.fields.is_empty());
    assert_eq!(none.status.rows, full.status.rows);
}
