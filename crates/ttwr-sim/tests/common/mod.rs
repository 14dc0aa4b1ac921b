//! What several log tests need: a real control log of `paper-ideal`, written by the simulator.

#![allow(dead_code, clippy::unwrap_used)] // each test crate uses some of these

use std::path::{Path, PathBuf};

use ttwr_sim::log::LogCompression;
use ttwr_sim::log::McapSink;
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::{ControllerChoice, Mode, Simulation};

/// The bytes of a real log of `duration_s` of paper-ideal under RAFLDC-sat (a 512 KiB chunk
/// about every 0.9 s).
pub fn real_log_bytes(duration_s: f64, compression: LogCompression) -> Vec<u8> {
    let mut s = builtin("paper-ideal").unwrap();
    s.duration_s = duration_s;
    let sim = Simulation::new(&s, ControllerChoice::RafldcSat, Mode::Continuous).unwrap();
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut sink = McapSink::with_compression(&mut buf, &sim, compression).unwrap();
        sim.run(&mut sink).unwrap();
    }
    buf.into_inner()
}

/// [`real_log_bytes`] written to `dir` as `<compression>.mcap`: its path and bytes.
pub fn real_log_file(dir: &Path, duration_s: f64, compression: LogCompression) -> (PathBuf, Vec<u8>) {
    let bytes = real_log_bytes(duration_s, compression);
    let path = dir.join(format!("{}.mcap", compression.name()));
    std::fs::write(&path, &bytes).unwrap();
    (path, bytes)
}
