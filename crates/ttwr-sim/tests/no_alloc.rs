//! The step loop does not allocate: a counting global allocator sees no allocation while a
//! whole run integrates into a sink that keeps nothing (the allocations of building the
//! simulation and of the summary happen outside the counted window).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use ttwr_sim::record::Summary;
use ttwr_sim::record::{LoopRecord, SampleRecord, Sink};
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::{ControllerChoice, Mode, SimError, Simulation};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Counts from the first sample to the last: the whole step loop.
struct Window {
    samples: u64,
    loops: u64,
    last_step: u64,
}

impl Sink for Window {
    fn on_loop(&mut self, _r: &LoopRecord<'_>) -> Result<(), SimError> {
        self.loops += 1;
        Ok(())
    }
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        if r.step == 0 {
            COUNTING.store(true, Ordering::Relaxed);
        }
        if r.step == self.last_step {
            COUNTING.store(false, Ordering::Relaxed);
        }
        self.samples += 1;
        Ok(())
    }
    fn end(&mut self, _s: &Summary) -> Result<(), SimError> {
        Ok(())
    }
}

#[test]
fn the_step_loop_does_not_allocate() {
    for (name, choice, mode) in [
        ("paper-case1", ControllerChoice::RafldcSat, Mode::Continuous),
        ("paper-case1-accel", ControllerChoice::RafldcSat, Mode::Continuous),
        ("paper-ideal", ControllerChoice::Fldc, Mode::Sampled),
        // robust with the off-axle correction (stable inversion) and the supervisor
        ("paper-case3", ControllerChoice::Robust, Mode::Continuous),
        ("paper-case2", ControllerChoice::Robust, Mode::Sampled),
    ] {
        let mut s = builtin(name).unwrap();
        s.duration_s = 30.0; // past the disturbance onset
        let sim = Simulation::new(&s, choice, mode).unwrap();
        let mut window = Window { samples: 0, loops: 0, last_step: s.steps() };
        ALLOCATIONS.store(0, Ordering::Relaxed);
        // a surviving run stops the count at its last sample, before the summary is built
        let summary = {
            let r = sim.run(&mut window);
            COUNTING.store(false, Ordering::Relaxed);
            r.unwrap()
        };
        let n = ALLOCATIONS.load(Ordering::Relaxed);
        assert!(window.samples > 1000, "{name}: {} samples", window.samples);
        // A failing run formats its reason and builds its summary once: a few dozen small
        // allocations, not one per step.
        let allowed = if summary.survived { 0 } else { 64 };
        assert!(n <= allowed, "{name} {choice} {mode}: {n} allocations inside the step loop");
    }
}
