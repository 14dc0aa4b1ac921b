//! A stop asked for (Ctrl-C, SIGTERM, an embedding interpreter's KeyboardInterrupt) during an
//! N-trailer run: the run ends at its next record with `SimError::Interrupted`, whatever the
//! sink, and a log being written is finished, marked interrupted and reads back. A file of its
//! own: the stop flag is the process's.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use ttwr_sim::log::{LogCompression, ReadOptions, read_log_file_with, tagged_path};
use ttwr_sim::ntrailer::{CHAIN_MESSAGE, ChainMcapSink, NullChainSink, run_chain};
use ttwr_sim::scenario::builtins;
use ttwr_sim::{Mode, SimError, interrupt};

#[test]
fn a_stop_ends_a_chain_run_at_its_next_record_and_finishes_its_log() {
    let s = builtins::ntrailer_builtin("ntrailer-2-lemniscate").unwrap();
    interrupt::request(interrupt::SIGINT);
    let without_log = run_chain(&s, Mode::Sampled, &mut NullChainSink);
    assert!(
        matches!(without_log, Err(SimError::Interrupted { signal, t_s: Some(t) }) if signal == interrupt::SIGINT && t == 0.0),
        "{without_log:?}"
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("n2.mcap");
    let with_log = {
        let mut sink = ChainMcapSink::create(&path, &s, LogCompression::Zstd).unwrap();
        run_chain(&s, Mode::Continuous, &mut sink)
    };
    let marked = tagged_path(&path, "interrupted");
    let read = read_log_file_with(&marked, &ReadOptions::of(CHAIN_MESSAGE));
    interrupt::clear();
    assert!(matches!(with_log, Err(SimError::Interrupted { .. })), "{with_log:?}");
    assert!(!path.exists(), "an interrupted log does not take the finished log's name");
    let read = read.unwrap();
    assert!(read.status.complete, "{:?}", read.status);
    assert_eq!(read.status.rows, 0, "stopped before its first record");
    // Once the flag is cleared the same run goes to its end.
    let summary = run_chain(&s, Mode::Sampled, &mut NullChainSink).unwrap();
    assert!(summary.survived);
}
