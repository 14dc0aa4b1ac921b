//! The MCAP log written on a writer thread: byte for byte the single-threaded sink's file for
//! every compression, readable back (zstd included), and a writer's failure (an I/O error, a
//! panic) comes back as the run's error, never a hang, never an abort.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::io::{Cursor, Seek, SeekFrom, Write};
use ttwr_sim::log::LogCompression;
use ttwr_sim::log::read_log_file;
use ttwr_sim::log::{McapSink, ThreadedMcapSink};
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::{ControllerChoice, Mode, SimError, Simulation};

/// `duration_s` of paper-ideal under RAFLDC-sat (every message field in use).
fn sim(duration_s: f64) -> Simulation {
    let mut s = builtin("paper-ideal").unwrap();
    s.duration_s = duration_s;
    Simulation::new(&s, ControllerChoice::RafldcSat, Mode::Continuous).unwrap()
}

#[test]
fn the_threaded_writer_writes_the_single_threaded_file_byte_for_byte() {
    // 9 s: several 512 KiB chunks, and many batches of the writer's queue.
    let sim = sim(9.0);
    let dir = tempfile::tempdir().unwrap();
    let mut sizes = Vec::new();
    for compression in [LogCompression::None, LogCompression::Lz4, LogCompression::Zstd] {
        let name = compression.name();
        let single = dir.path().join(format!("{name}-single.mcap"));
        let threaded = dir.path().join(format!("{name}-threaded.mcap"));
        let a = sim.run(&mut McapSink::create(&single, &sim, compression).unwrap()).unwrap();
        let b = sim.run(&mut ThreadedMcapSink::create(&threaded, &sim, compression).unwrap()).unwrap();
        assert_eq!(a, b, "{name}: the same run");
        let (single, threaded) = (std::fs::read(&single).unwrap(), std::fs::read(&threaded).unwrap());
        assert!(single.len() > 100_000, "{name}: a real log");
        assert!(single == threaded, "{name}: {} and {} bytes differ", single.len(), threaded.len());
        let back = read_log_file(&dir.path().join(format!("{name}-threaded.mcap"))).unwrap();
        assert!(back.status.complete && !back.status.truncated(), "{name}: {:?}", back.status);
        assert_eq!(back.status.rows, 9_001, "{name}");
        sizes.push(single.len());
    }
    // zstd and LZ4 both compress (zstd at its speed level a little less than LZ4).
    assert!(sizes[1] < sizes[0] && sizes[2] < sizes[0], "none, lz4, zstd sizes: {sizes:?}");
}

/// Writes to memory until `limit` bytes have gone through, then fails (`panic` false: an I/O
/// error as a full disk gives) or panics once.
struct FailingWriter {
    inner: Cursor<Vec<u8>>,
    limit: u64,
    panic: bool,
}

impl Write for FailingWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.inner.position() + buf.len() as u64 > self.limit {
            if self.panic {
                // Once: the writes of the unwinding (finishing the file as partial) then fail
                // as I/O errors, as after a bug in the writer's own code.
                self.panic = false;
                panic!("injected writer panic");
            }
            return Err(std::io::Error::other("injected: no space left on device"));
        }
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for FailingWriter {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

fn failing(limit: u64, panic: bool) -> FailingWriter {
    FailingWriter { inner: Cursor::new(Vec::new()), limit, panic }
}

/// The error and its sources, as one line.
fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(&format!(": {s}"));
        source = s.source();
    }
    text
}

#[test]
fn a_writer_io_error_is_the_runs_error_as_on_one_thread() {
    let sim = sim(9.0);
    for compression in [LogCompression::None, LogCompression::Zstd] {
        let mut whole = Cursor::new(Vec::new());
        sim.run(&mut McapSink::with_compression(&mut whole, &sim, compression).unwrap()).unwrap();
        let size = whole.into_inner().len() as u64;
        // Mid-run (a chunk's write) and at the end (the summary section after the last chunk).
        for limit in [size / 2, size - 64] {
            let mut single = McapSink::with_compression(failing(limit, false), &sim, compression).unwrap();
            let threaded = McapSink::with_compression(failing(limit, false), &sim, compression).unwrap();
            let single = sim.run(&mut single).map(|_| ()).unwrap_err();
            let threaded = sim.run(&mut ThreadedMcapSink::spawn(threaded).unwrap()).map(|_| ()).unwrap_err();
            let text = chain(&threaded);
            assert!(text.contains("injected: no space left on device"), "{compression:?} {limit}: {text}");
            assert_eq!(text, chain(&single), "{compression:?}, limit {limit} of {size}");
        }
    }
}

#[test]
fn a_writer_panic_is_an_error_not_an_abort() {
    let sim = sim(9.0);
    let sink = McapSink::with_compression(failing(1 << 20, true), &sim, LogCompression::None).unwrap();
    let e = sim.run(&mut ThreadedMcapSink::spawn(sink).unwrap()).map(|_| ()).unwrap_err();
    assert!(matches!(e, SimError::Io(_)), "{e:?}");
    assert!(e.to_string().contains("log writer thread panicked: injected writer panic"), "{e}");
}

#[test]
fn a_created_log_that_fails_at_its_end_names_its_file() {
    // A directory in the way of the final name: the rename at the end, on the writer, fails.
    let sim = sim(0.5);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("blocked.mcap");
    std::fs::create_dir(&path).unwrap();
    std::fs::write(path.join("keep"), b"x").unwrap();
    let mut sink = ThreadedMcapSink::create(&path, &sim, LogCompression::Zstd).unwrap();
    let e = sim.run(&mut sink).map_err(|e| SimError::in_file(&path, e)).map(|_| ()).unwrap_err();
    assert!(e.to_string().contains("blocked.mcap"), "{e}");
}

#[test]
fn the_cli_writes_zstd_logs_that_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("ideal.mcap");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_ttwr-sim"))
        .args(["run", "paper-ideal", "--controller", "fldc", "--compression", "zstd", "--out"])
        .arg(&log)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let back = read_log_file(&log).unwrap();
    assert!(back.status.complete && back.status.rows == 50_001, "{:?}", back.status);
    assert!(!dir.path().join("ideal.incomplete.mcap").exists());
}

/// Stops the run with an error at a sample the 3D view does not draw.
struct StopAt(u64);

impl ttwr_sim::record::Sink for StopAt {
    fn on_sample(&mut self, r: &ttwr_sim::record::SampleRecord) -> Result<(), SimError> {
        if r.step == self.0 { Err(SimError::TooLarge("stopped by the test".into())) } else { Ok(()) }
    }
}

#[test]
fn a_run_stopped_by_another_sink_leaves_the_same_partial_log() {
    let sim = sim(3.0);
    let dir = tempfile::tempdir().unwrap();
    let (single, threaded) = (dir.path().join("single.mcap"), dir.path().join("threaded.mcap"));
    let mut pair = (McapSink::create(&single, &sim, LogCompression::Lz4).unwrap(), StopAt(2_345));
    assert!(sim.run(&mut pair).is_err());
    drop(pair);
    let mut pair = (ThreadedMcapSink::create(&threaded, &sim, LogCompression::Lz4).unwrap(), StopAt(2_345));
    assert!(sim.run(&mut pair).is_err());
    drop(pair);
    let single = std::fs::read(dir.path().join("single.partial.mcap")).unwrap();
    let threaded_bytes = std::fs::read(dir.path().join("threaded.partial.mcap")).unwrap();
    assert!(single == threaded_bytes, "{} and {} bytes differ", single.len(), threaded_bytes.len());
    assert!(!threaded.exists(), "a partial log never takes the complete one's name");
    let back = read_log_file(&dir.path().join("threaded.partial.mcap")).unwrap();
    assert_eq!(back.status.rows, 2_346, "the loops of steps 0 to 2345: {:?}", back.status);
}
