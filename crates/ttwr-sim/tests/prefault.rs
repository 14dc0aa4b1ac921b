//! The recorder's buffers faulted in on a helper thread: the ranges handed to the kernel lie
//! inside the reserved, unwritten capacity; the advice keeps contents; a run with it records
//! exactly what a run without it records.

use ttwr_sim::record::Recorder;
use ttwr_sim::run::{PREFAULT_MIN_BYTES, populate, run_with_prefault, spare_ranges};
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::{ControllerChoice, Mode, Simulation};

#[test]
fn spare_ranges_are_whole_pages_inside_the_unwritten_capacity() {
    let mut r = Recorder::with_capacity(50_001);
    r.t.extend_from_slice(&[1.0; 1000]);
    let t_written_end = r.t.as_ptr() as usize + 1000 * 8;
    let ranges = spare_ranges(&mut r);
    assert_eq!(ranges.len(), 9, "one range per column");
    let columns: [&Vec<f64>; 9] =
        [&r.t, &r.q, &r.q_ref, &r.u, &r.u_c, &r.tau_cmd, &r.tau, &r.gamma_hat, &r.e];
    for (&(start, len), column) in ranges.iter().zip(columns) {
        assert_eq!(start % 4096, 0);
        assert_eq!(len % 4096, 0);
        assert!(len > 0);
        let begin = column.as_ptr() as usize + column.len() * 8;
        let end = column.as_ptr() as usize + column.capacity() * 8;
        assert!(start >= begin && start + len <= end, "{start:#x}+{len} outside {begin:#x}..{end:#x}");
    }
    assert!(ranges[0].0 >= t_written_end, "the written rows are not advised");
    let bytes: usize = ranges.iter().map(|&(_, len)| len).sum();
    assert!((PREFAULT_MIN_BYTES..=25 * 50_001 * 8).contains(&bytes));
}

#[test]
fn a_recorder_without_reserve_has_no_ranges() {
    assert!(spare_ranges(&mut Recorder::default()).is_empty());
}

#[cfg(target_os = "linux")]
#[test]
fn the_advice_keeps_contents_and_refuses_unmapped_memory() {
    let data: Vec<u64> = (0..(1u64 << 18)).map(|i| i.wrapping_mul(0x9e37_79b9_7f4a_7c15)).collect();
    let start = (data.as_ptr() as usize).div_ceil(4096) * 4096;
    let end = (data.as_ptr() as usize + data.len() * 8) / 4096 * 4096;
    assert!(populate(&[(start, end - start)]), "kernel ≥ 5.14 takes MADV_POPULATE_WRITE");
    assert!(data.iter().enumerate().all(|(i, &v)| v == (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)));
    // Page zero is never mapped: the kernel refuses, and nothing else happens.
    assert!(!populate(&[(0, 4096)]));
}

#[test]
fn a_run_with_the_helper_records_what_a_run_without_it_records() {
    let scenario = builtin("paper-ideal").unwrap();
    let sim = Simulation::new(&scenario, ControllerChoice::Fldc, Mode::Continuous).unwrap();
    let rows = usize::try_from(scenario.steps()).unwrap() + 1;
    let mut plain = Recorder::with_capacity(rows);
    let plain_summary = sim.run(&mut plain).unwrap();
    let mut helped = Recorder::with_capacity(rows);
    let helped_summary = run_with_prefault(&mut helped, |r| sim.run(r)).unwrap();
    assert_eq!(plain, helped);
    assert_eq!(
        serde_json::to_string(&plain_summary).unwrap(),
        serde_json::to_string(&helped_summary).unwrap()
    );
    assert_eq!(helped.len(), rows);
}

/// A fresh anonymous mapping of `pages` pages, unmapped when dropped.
#[cfg(target_os = "linux")]
struct Mapping {
    start: usize,
    len: usize,
}

#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
impl Mapping {
    fn new(pages: usize) -> Self {
        let len = pages * 4096;
        // SAFETY: a new private anonymous mapping; nothing else refers to it.
        let p = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                len,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                -1,
                0,
            )
        };
        assert_ne!(p, libc::MAP_FAILED);
        Self { start: p as usize, len }
    }

    fn touch(&self, page: usize) {
        // SAFETY: the byte lies inside this mapping, which is readable and writable.
        unsafe { std::ptr::write_volatile((self.start + page * 4096) as *mut u8, 1) }
    }
}

#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
impl Drop for Mapping {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `new`, unmapped once.
        unsafe { libc::munmap(self.start as *mut libc::c_void, self.len) };
    }
}

#[cfg(target_os = "linux")]
#[test]
fn only_the_pages_not_in_memory_yet_are_missing_and_populating_maps_them() {
    use ttwr_sim::run::missing_pages;
    let m = Mapping::new(64);
    let page = |k: usize| m.start + k * 4096;
    assert_eq!(missing_pages(&[(m.start, m.len)]), vec![(m.start, m.len)], "a fresh mapping");
    for k in [3, 10, 11, 12, 63] {
        m.touch(k);
    }
    let missing = missing_pages(&[(m.start, m.len)]);
    assert_eq!(missing, vec![(page(0), 3 * 4096), (page(4), 6 * 4096), (page(13), 50 * 4096)]);
    assert!(populate(&missing));
    assert!(missing_pages(&[(m.start, m.len)]).is_empty(), "populated pages are in memory");
}
