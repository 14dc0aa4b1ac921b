//! The log reader against hostile bytes: a real log cut at many offsets, random byte flips and
//! garbage never panic or allocate beyond the file; a log without footer gives every complete
//! chunk, marked truncated, and `recover` rewrites it as a valid log.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ttwr_sim::log::LogCompression;
use ttwr_sim::log::MAGIC;
use ttwr_sim::log::{LogData, read_log};
use ttwr_sim::log::{RECOVERY_METADATA, recover_into};

mod common;
use common::real_log_bytes;

/// A tiny deterministic generator (xorshift64*), so that failures reproduce.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// The recovered rows are a prefix of the complete log's rows, value for value.
fn assert_prefix(part: &LogData, full: &LogData) {
    for (p, f) in part.columns.iter().zip(&full.columns) {
        assert!(p.len() <= f.len());
        assert!(p.iter().zip(f).all(|(a, b)| a.to_bits() == b.to_bits()), "recovered rows differ");
    }
}

#[test]
fn a_log_cut_anywhere_reads_back_its_complete_chunks_marked_truncated() {
    for compression in [LogCompression::Lz4, LogCompression::None, LogCompression::Zstd] {
        let bytes = real_log_bytes(12.0, compression);
        let full = read_log(&bytes).unwrap();
        assert!(full.status.complete && !full.status.truncated(), "{:?}", full.status);
        assert_eq!(full.status.rows, 12_001);
        assert!(full.status.chunks >= 2, "the test needs several chunks: {:?}", full.status);
        assert!(full.metadata.iter().any(|(n, _)| n == "result"));

        // Every offset near both ends, and 400 spread over the file.
        let n = bytes.len();
        let mut offsets: Vec<usize> = (0..1024.min(n)).chain(n.saturating_sub(700)..n).collect();
        offsets.extend((0..400).map(|i| i * n / 400));
        offsets.sort_unstable();
        offsets.dedup();
        let (mut errors, mut best) = (0, 0);
        let mut last_rows = 0;
        for &cut in &offsets {
            match read_log(&bytes[..cut]) {
                Ok(part) => {
                    assert!(!part.status.complete, "a cut file is never complete (cut at {cut})");
                    assert!(part.status.truncated() && part.status.problem.is_some());
                    assert!(part.status.rows >= last_rows, "more bytes never give fewer rows");
                    last_rows = part.status.rows;
                    best = best.max(part.status.rows);
                    assert_prefix(&part, &full);
                }
                Err(e) => {
                    assert!(!e.is_empty());
                    errors += 1;
                }
            }
        }
        // Cut just before the footer, every message of the data section is there.
        assert_eq!(best, full.status.rows, "{compression:?}");
        assert!(errors > 0, "cuts inside the first chunk have nothing to recover");
        eprintln!(
            "{compression:?}: {} cuts of a {n}-byte log: {errors} errors, the others recovered up to {best} rows",
            offsets.len()
        );
    }
}

#[test]
fn random_byte_flips_never_panic_and_never_invent_rows() {
    let bytes = real_log_bytes(8.0, LogCompression::Lz4);
    let full = read_log(&bytes).unwrap();
    let mut rng = Rng(0x5EED_1234_ABCD_0001);
    let (mut ok, mut err, mut flagged) = (0, 0, 0);
    for _ in 0..1500 {
        let mut b = bytes.clone();
        for _ in 0..1 + rng.below(8) {
            let i = rng.below(b.len());
            b[i] ^= 1 + rng.below(255) as u8;
        }
        match read_log(&b) {
            Ok(d) => {
                ok += 1;
                assert!(d.status.rows <= full.status.rows);
                flagged += usize::from(d.status.truncated());
            }
            Err(e) => {
                assert!(!e.is_empty());
                err += 1;
            }
        }
    }
    eprintln!("1500 flipped logs: {ok} read ({flagged} marked truncated or damaged), {err} errors");
}

#[test]
fn garbage_and_lying_lengths_are_errors_not_aborts() {
    let mut rng = Rng(42);
    for len in [0usize, 1, 7, 8, 9, 16, 100, 4096, 100_000] {
        for prefix in [false, true] {
            let mut b: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
            if prefix && len >= 8 {
                b[..8].copy_from_slice(MAGIC);
            }
            assert!(read_log(&b).is_err(), "garbage of {len} bytes (magic: {prefix}) read as a log");
        }
    }
    // A record that claims 2^63 bytes, and a chunk that claims to expand to 2^62.
    let mut b = MAGIC.to_vec();
    b.push(0x01);
    b.extend_from_slice(&(1u64 << 63).to_le_bytes());
    assert!(read_log(&b).is_err());
    let mut b = MAGIC.to_vec();
    b.push(0x01); // header: two empty strings
    b.extend_from_slice(&8u64.to_le_bytes());
    b.extend_from_slice(&[0; 8]);
    let mut chunk = Vec::new();
    chunk.extend_from_slice(&0u64.to_le_bytes());
    chunk.extend_from_slice(&0u64.to_le_bytes());
    chunk.extend_from_slice(&(1u64 << 62).to_le_bytes());
    chunk.extend_from_slice(&0u32.to_le_bytes());
    chunk.extend_from_slice(&3u32.to_le_bytes());
    chunk.extend_from_slice(b"lz4");
    chunk.extend_from_slice(&4u64.to_le_bytes());
    chunk.extend_from_slice(&[0x04, 0x22, 0x4D, 0x18]);
    b.push(0x06);
    b.extend_from_slice(&(chunk.len() as u64).to_le_bytes());
    b.extend_from_slice(&chunk);
    let e = read_log(&b).unwrap_err();
    assert!(e.contains("no complete chunk") && e.contains("declares"), "{e}");
    // A real log's header followed by garbage.
    let real = real_log_bytes(0.2, LogCompression::Lz4);
    let mut b = real[..40].to_vec();
    b.extend((0..10_000).map(|_| rng.next() as u8));
    assert!(read_log(&b).is_err());
}

#[test]
fn recover_rewrites_a_cut_log_as_a_valid_one() {
    let bytes = real_log_bytes(12.0, LogCompression::Lz4);
    let full = read_log(&bytes).unwrap();
    let cut = &bytes[..bytes.len() * 3 / 4];
    let part = read_log(cut).unwrap();
    assert!(part.status.rows > 0 && part.status.rows < full.status.rows);
    let mut out = std::io::Cursor::new(Vec::new());
    let r = recover_into(cut, &mut out).unwrap();
    assert!(!r.source_complete && r.problem.is_some());
    assert_eq!(r.messages, part.status.messages);
    let fixed = read_log(out.get_ref()).unwrap();
    assert!(fixed.status.complete && !fixed.status.truncated(), "{:?}", fixed.status);
    assert_eq!(fixed.status.rows, part.status.rows);
    assert_prefix(&fixed, &full);
    let md = fixed.metadata.iter().find(|(n, _)| n == RECOVERY_METADATA).expect("recovery metadata");
    assert_eq!(md.1["messages"], r.messages.to_string());
    assert_eq!(md.1["source_complete"], "false");
    // The mcap crate reads the result too.
    let n = mcap::MessageStream::new(out.get_ref()).unwrap().filter(Result::is_ok).count() as u64;
    assert_eq!(n, r.messages);
    // A complete log recovers to the same rows and metadata.
    let mut out = std::io::Cursor::new(Vec::new());
    let r = recover_into(&bytes, &mut out).unwrap();
    assert!(r.source_complete && r.problem.is_none());
    let again = read_log(out.get_ref()).unwrap();
    assert_eq!(again.status.rows, full.status.rows);
    assert!(again.metadata.iter().any(|(n, _)| n == "result"));
    eprintln!(
        "cut at 3/4: {} of {} rows recovered ({} messages)",
        part.status.rows, full.status.rows, r.messages
    );
}
