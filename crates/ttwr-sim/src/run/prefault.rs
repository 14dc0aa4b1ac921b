//! Faulting in a recorder's reserved buffers on another core while the run fills them.
//!
//! A 50 s run at 1 ms records 10 MB; written for the first time, those pages cost the
//! simulation thread about 1,300 page faults (measured: ~5 ms of a ~35 ms run). Asking the
//! kernel to map them writable from a helper thread (`MADV_POPULATE_WRITE`, Linux 5.14) moves
//! that work to a free core. The kernel maps the pages without touching their contents, so the
//! simulation thread writing the same buffers meanwhile is not a data race: no memory is read
//! or written by the helper. Elsewhere, or where the kernel refuses the advice, nothing is done
//! and the run faults its pages in as before.
//!
//! The free core is counted, not assumed: runs on every core at once (`simulate_many` with two
//! workers on two cores) leave none, and a helper there took the second worker's time (measured
//! on the 2-core machine: 1.36–1.55× throughput for two workers over one, against 1.89–1.91×
//! without helpers), so the helper only starts while the runs in progress leave a core idle.

use core::sync::atomic::{AtomicUsize, Ordering};

use crate::record::recorder::Recorder;

/// Recorded runs in progress in this process (each counts itself while it runs).
static RUNS_IN_PROGRESS: AtomicUsize = AtomicUsize::new(0);

/// A run counted in [`RUNS_IN_PROGRESS`] until it is dropped (a panicking run included).
struct InProgress;

impl InProgress {
    /// Counts one more run; returns its guard and how many runs are in progress with it.
    fn start() -> (Self, usize) {
        (Self, RUNS_IN_PROGRESS.fetch_add(1, Ordering::Relaxed) + 1)
    }
}

impl Drop for InProgress {
    fn drop(&mut self) {
        RUNS_IN_PROGRESS.fetch_sub(1, Ordering::Relaxed);
    }
}

/// The recorded runs in progress in this process ([`run_with_prefault`] calls not yet returned).
pub fn runs_in_progress() -> usize {
    RUNS_IN_PROGRESS.load(Ordering::Relaxed)
}

/// Whether a helper thread would have a core to itself: fewer runs in progress (this one
/// included) than cores.
pub fn core_is_free(runs_in_progress: usize, cores: usize) -> bool {
    runs_in_progress < cores
}

/// Below this many reserved bytes a helper thread costs more than the faults it saves.
pub const PREFAULT_MIN_BYTES: usize = 1 << 20;

/// The page-aligned address ranges (start, length) of a recorder's unused capacity: the memory
/// its run will write. Plain numbers, not references: the ranges are only handed to the kernel.
pub fn spare_ranges(recorder: &mut Recorder) -> Vec<(usize, usize)> {
    let page = page_size();
    let columns = [
        &mut recorder.t,
        &mut recorder.q,
        &mut recorder.q_ref,
        &mut recorder.u,
        &mut recorder.u_c,
        &mut recorder.tau_cmd,
        &mut recorder.tau,
        &mut recorder.gamma_hat,
        &mut recorder.e,
    ];
    columns
        .into_iter()
        .filter_map(|column| {
            let spare = column.spare_capacity_mut();
            let start = spare.as_ptr() as usize;
            let end = start + core::mem::size_of_val(spare);
            // Whole pages only: the advice takes a page-aligned start.
            let first = start.div_ceil(page) * page;
            let last = end / page * page;
            (last > first).then(|| (first, last - first))
        })
        .collect()
}

/// The parts of `ranges` (page-aligned, as from [`spare_ranges`]) whose pages are not in memory
/// yet: what the run would fault in. A recorder's buffers often reuse memory a previous run
/// freed (the allocator keeps it), and advising those pages again is work for nothing: measured
/// in a loop of `ttwr.simulate` calls, about 430 of its 2,450 pages were missing per run, and
/// advising all of them cost the helper ~14 ms of CPU per run. Where the kernel cannot tell
/// (off Linux, or it refuses), the whole range.
pub fn missing_pages(ranges: &[(usize, usize)]) -> Vec<(usize, usize)> {
    let page = page_size();
    let mut missing = Vec::new();
    for &(start, len) in ranges {
        let Some(resident) = resident_pages(start, len, page) else {
            missing.push((start, len));
            continue;
        };
        let mut run_start = None;
        for (i, in_memory) in resident.into_iter().enumerate() {
            let addr = start + i * page;
            match (in_memory, run_start) {
                (false, None) => run_start = Some(addr),
                (true, Some(s)) => {
                    missing.push((s, addr - s));
                    run_start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = run_start {
            missing.push((s, start + len - s));
        }
    }
    missing
}

/// Maps `ranges` writable, ahead of their first write. Returns whether the kernel took the
/// advice for every range (false off Linux or on kernels older than 5.14).
pub fn populate(ranges: &[(usize, usize)]) -> bool {
    ranges.iter().all(|&(start, len)| populate_range(start, len))
}

#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn page_size() -> usize {
    // SAFETY: sysconf reads a constant of the system.
    let size = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    usize::try_from(size).ok().filter(|&s| s > 0).unwrap_or(4096)
}

#[cfg(not(target_os = "linux"))]
fn page_size() -> usize {
    4096
}

#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn populate_range(start: usize, len: usize) -> bool {
    // MADV_POPULATE_WRITE, from <linux/mman.h> (libc 0.2 does not name it on every target).
    const MADV_POPULATE_WRITE: libc::c_int = 23;
    // SAFETY: madvise reads and writes no memory of this process; for MADV_POPULATE_WRITE it
    // only installs writable page-table entries for mapped pages, preserving their contents. A
    // range that is not (or no longer) mapped gives an error (ENOMEM), nothing else.
    unsafe { libc::madvise(start as *mut libc::c_void, len, MADV_POPULATE_WRITE) == 0 }
}

#[cfg(not(target_os = "linux"))]
fn populate_range(_start: usize, _len: usize) -> bool {
    false
}

/// Whether each page of the page-aligned range [start, start + len) is in memory.
#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn resident_pages(start: usize, len: usize, page: usize) -> Option<Vec<bool>> {
    let mut status = vec![0u8; len.div_ceil(page)];
    // SAFETY: mincore writes one byte per page of the range into `status`, which holds one byte
    // for each of them; it reads and writes no memory of the range itself. `start` is
    // page-aligned. A range that is not mapped gives an error (ENOMEM), nothing else.
    let ok = unsafe { libc::mincore(start as *mut libc::c_void, len, status.as_mut_ptr()) } == 0;
    ok.then(|| status.into_iter().map(|b| b & 1 == 1).collect())
}

#[cfg(not(target_os = "linux"))]
fn resident_pages(_start: usize, _len: usize, _page: usize) -> Option<Vec<bool>> {
    None
}

/// Runs `run` on this thread while a helper thread populates `recorder`'s reserved buffers,
/// where they are large enough and the recorded runs in progress leave a core free for it
/// ([`core_is_free`]). `run` gets the recorder.
pub fn run_with_prefault<R>(recorder: &mut Recorder, run: impl FnOnce(&mut Recorder) -> R) -> R {
    let (_counted, runs) = InProgress::start();
    let ranges = missing_pages(&spare_ranges(recorder));
    let bytes: usize = ranges.iter().map(|&(_, len)| len).sum();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if bytes < PREFAULT_MIN_BYTES || !core_is_free(runs, cores) {
        return run(recorder);
    }
    // Scoped: the helper has finished before the recorder is handed on or dropped. Should the
    // run outgrow the reservation, a column moves and its old range is freed while the helper
    // may still advise it: the kernel then refuses (unmapped) or maps heap pages early, and
    // either is harmless. A helper that cannot be started leaves the faults to the run.
    std::thread::scope(|s| {
        let _helper =
            std::thread::Builder::new().name("ttwr-prefault".into()).spawn_scoped(s, || populate(&ranges));
        run(recorder)
    })
}
