//! What logging costs a run, as ratios measured in the same minutes: the 50 s `paper-ideal` FLDC
//! continuous run unlogged and logged every loop on a writer thread (`ThreadedMcapSink`), to a
//! file (as `ttwr-sim run` writes it, in a temporary folder) and into memory (a fresh buffer per
//! run, as the `threaded_*` cases of the `sim` bench), for each chunk compression. The cases take
//! turns round by round, so that a noisy machine slows them alike; it prints, per case, the min
//! and median wall time, their ratios to the unlogged run's, and the simulation thread's own CPU
//! time (Linux), which tells what logging costs that thread from what it waits for the writer.
//! One more case writes into memory that earlier runs already wrote (`threaded_mapped_*`): the
//! writer's own work without the kernel's first mapping of the output's pages.
//!
//!     cargo bench -p ttwr-sim --bench logging_ratio [-- ROUNDS]

#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::io::{Cursor, Seek, SeekFrom, Write};
use std::sync::{Arc, Mutex};
use std::time::Instant;
use ttwr_sim::log::LogCompression;
use ttwr_sim::log::{McapSink, ThreadedMcapSink};
use ttwr_sim::record::NullSink;
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::{ControllerChoice, Mode, Simulation};

/// This thread's CPU time in ms (Linux), to tell its own work from its waiting.
#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn thread_cpu_ms() -> Option<f64> {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec, which `ts` is.
    let ok = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } == 0;
    ok.then_some(ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6)
}

#[cfg(not(target_os = "linux"))]
fn thread_cpu_ms() -> Option<f64> {
    None
}

/// An output buffer kept from one run to the next, so that its pages stay mapped.
#[derive(Clone, Default)]
struct Kept(Arc<Mutex<Vec<u8>>>);

impl Write for Kept {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().map_err(|_| std::io::Error::other("poisoned"))?.extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for Kept {
    fn seek(&mut self, _pos: SeekFrom) -> std::io::Result<u64> {
        Err(std::io::Error::other("the log writer does not seek"))
    }
}

#[derive(Clone, Copy)]
enum Target {
    Unlogged,
    Memory(LogCompression),
    Mapped(LogCompression),
    File(LogCompression),
}

fn name(t: Target) -> String {
    match t {
        Target::Unlogged => "unlogged".into(),
        Target::Memory(c) => format!("threaded_memory_{}", c.name()),
        Target::Mapped(c) => format!("threaded_mapped_{}", c.name()),
        Target::File(c) => format!("threaded_file_{}", c.name()),
    }
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

fn main() {
    let rounds: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(15).max(1);
    let scenario = builtin("paper-ideal").unwrap();
    let sim = Simulation::new(&scenario, ControllerChoice::Fldc, Mode::Continuous).unwrap();
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = dir.path().join("run.mcap");
    let mut targets = vec![Target::Unlogged];
    for c in [LogCompression::None, LogCompression::Lz4, LogCompression::Zstd] {
        targets.push(Target::Memory(c));
        targets.push(Target::File(c));
    }
    targets.push(Target::Mapped(LogCompression::Zstd));
    let kept = Kept::default();
    kept.0.lock().unwrap().resize(40 << 20, 1);
    let mut wall = vec![Vec::new(); targets.len()];
    let mut cpu = vec![Vec::new(); targets.len()];
    for round in 0..=rounds {
        for (k, &target) in targets.iter().enumerate() {
            // Each file case writes a new file: the previous one is deleted here, untimed (its
            // release is the kernel's work, ~12 ms for 24 MB on the 2-core machine's ext4, and
            // would otherwise be timed in a later case).
            let _ = std::fs::remove_file(&path);
            let (start, cpu_start) = (Instant::now(), thread_cpu_ms());
            match target {
                Target::Unlogged => {
                    sim.run(&mut NullSink).unwrap();
                }
                Target::Memory(c) => {
                    let sink = McapSink::with_compression(Cursor::new(Vec::with_capacity(40 << 20)), &sim, c)
                        .unwrap();
                    sim.run(&mut ThreadedMcapSink::spawn(sink).unwrap()).unwrap();
                }
                Target::Mapped(c) => {
                    kept.0.lock().unwrap().clear();
                    let sink = McapSink::with_compression(kept.clone(), &sim, c).unwrap();
                    sim.run(&mut ThreadedMcapSink::spawn(sink).unwrap()).unwrap();
                }
                Target::File(c) => {
                    sim.run(&mut ThreadedMcapSink::create(&path, &sim, c).unwrap()).unwrap();
                }
            }
            let elapsed_ms = start.elapsed().as_secs_f64() * 1e3;
            // Round 0 warms up (page cache, allocator, the file's first creation).
            if round > 0 {
                wall[k].push(elapsed_ms);
                if let (Some(a), Some(b)) = (cpu_start, thread_cpu_ms()) {
                    cpu[k].push(b - a);
                }
            }
        }
    }
    let wall: Vec<Vec<f64>> = wall.into_iter().map(sorted).collect();
    let (base_min, base_med) = (wall[0][0], wall[0][rounds / 2]);
    println!("{rounds} rounds, each case once per round in turn; ratios to the unlogged run");
    println!(
        "{:26} {:>8} {:>8} {:>8} {:>8} {:>14}",
        "case", "min ms", "med ms", "min ×", "med ×", "sim cpu med ms"
    );
    for (k, &target) in targets.iter().enumerate() {
        let (min, med) = (wall[k][0], wall[k][rounds / 2]);
        let cpu_med = sorted(cpu[k].clone()).get(rounds / 2).map_or("-".into(), |c| format!("{c:.2}"));
        println!(
            "{:26} {min:8.2} {med:8.2} {:8.3} {:8.3} {cpu_med:>14}",
            name(target),
            min / base_min,
            med / base_med
        );
    }
}
