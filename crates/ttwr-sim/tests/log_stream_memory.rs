//! The streaming reader's memory does not grow with the file: a counting global allocator sees,
//! while a log of many chunks is read from its file keeping few rows, no allocation larger
//! than the log's largest chunk and a peak of live heap bytes of a few chunks, a small part of
//! the file. Counted in bytes allocated, not in time: nothing here depends on the machine.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use ttwr_sim::log::LogCompression;
use ttwr_sim::log::McapSink;
use ttwr_sim::log::{ReadOptions, read_log_file_with};
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::{ControllerChoice, Mode, Simulation};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
/// Heap bytes allocated and not freed since counting began (frees of older blocks may take it
/// below zero: it wraps, and [`PEAK`] is only updated from allocations).
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
static LARGEST: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed).wrapping_add(layout.size());
            if (live as isize) > 0 {
                PEAK.fetch_max(live, Ordering::Relaxed);
            }
            LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if COUNTING.load(Ordering::Relaxed) {
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    // No `realloc`: the default one allocates the new block and frees the old through the two
    // above, so that a growing buffer is counted at both sizes while it is copied.
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn reading_a_log_from_its_file_holds_a_few_chunks_not_the_file() {
    // 40 s of paper-ideal: about 45 chunks of 512 KiB, 40,001 rows.
    let mut s = builtin("paper-ideal").unwrap();
    s.duration_s = 40.0;
    let sim = Simulation::new(&s, ControllerChoice::RafldcSat, Mode::Continuous).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for compression in [LogCompression::Zstd, LogCompression::Lz4, LogCompression::None] {
        let path = dir.path().join("run.mcap");
        {
            let mut sink = McapSink::create(&path, &sim, compression).unwrap();
            sim.run(&mut sink).unwrap();
            sink.finish().unwrap();
        }
        let bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let chunk = summary.chunk_indexes.iter().map(|c| c.uncompressed_size as usize).max().unwrap();
        assert!(summary.chunk_indexes.len() > 20, "the test needs many chunks");
        let file = bytes.len();
        drop(bytes);

        // One row in 1000, two columns: 41 rows of 16 bytes, so that what is left is the reader.
        let options =
            ReadOptions::default().with_columns(&["t", "x"]).unwrap().with_record_every(1000).unwrap();
        LIVE.store(0, Ordering::Relaxed);
        PEAK.store(0, Ordering::Relaxed);
        LARGEST.store(0, Ordering::Relaxed);
        COUNTING.store(true, Ordering::Relaxed);
        let log = read_log_file_with(&path, &options);
        COUNTING.store(false, Ordering::Relaxed);
        let log = log.unwrap();
        assert_eq!(log.status.rows_logged, 40_001);
        assert_eq!(log.status.rows, 41);
        let (peak, largest) = (PEAK.load(Ordering::Relaxed), LARGEST.load(Ordering::Relaxed));
        eprintln!(
            "{compression:?}: file {file} bytes, largest chunk {chunk}: peak heap {peak}, largest block {largest}"
        );
        // The decompressed chunk is the largest block (a decoder's window is at most as large);
        // the peak is that chunk, the decoder's state and the file buffer, whatever the file.
        assert!(largest <= chunk, "{compression:?}: a block of {largest} bytes, chunks of {chunk}");
        assert!(peak <= 2 * chunk + (512 << 10), "{compression:?}: peak {peak}, chunks of {chunk}");
        assert!(peak * 8 < file, "{compression:?}: peak {peak} for a file of {file}");
    }
}
