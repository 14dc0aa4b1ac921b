//! # ttwr-firmware
//!
//! Cortex-M4F firmware for QEMU's `mps2-an386` that runs the ttwr closed loops
//! ([`ttwr_loop`]: paper-ideal, and the robust loop on paper-case1) and reports over
//! semihosting. This library holds what every binary shares:
//! the exit path, the fault handlers, the report lines, and the measuring tools of the
//! benchmark ([`measure`]).
//!
//! Every way out ends in a semihosting exit, which QEMU turns into its own exit status: 0 only
//! when [`finish`] is called with success, 1 on an error value, a panic or a hard fault. A
//! firmware that hangs instead is caught by the caller's timeout.
#![no_std]

pub mod bench;
pub mod measure;

use core::panic::PanicInfo;
use cortex_m::peripheral::SCB;
use cortex_m::peripheral::scb::FpuAccessMode;
use cortex_m_rt::{ExceptionFrame, exception};
use cortex_m_semihosting::{debug, hprintln};
use ttwr_loop::report::{ErrorLine, ReportLines, STATUS_OK};
use ttwr_loop::{LoopError, LoopScenario, ReportReal, SampledLoop, run};

/// Ends the program through semihosting: QEMU exits with status 0 if `success`, else 1.
pub fn exit(success: bool) -> ! {
    debug::exit(if success { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
    // Only reached without a semihosting host (a board with no debugger attached).
    loop {
        cortex_m::asm::wfi();
    }
}

/// Prints the closing status line ([`STATUS_OK`] on success) and exits with the matching status.
pub fn finish(success: bool) -> ! {
    if success {
        hprintln!("{}", STATUS_OK);
    } else {
        hprintln!("status failed");
    }
    exit(success)
}

/// Prints the FPU's access mode and whether float code may run. cortex-m-rt's reset handler
/// sets CPACR.CP10/CP11 for `-eabihf` targets; this makes that visible in the log.
pub fn check_fpu() -> bool {
    let enabled = matches!(SCB::fpu_access_mode(), FpuAccessMode::Enabled);
    hprintln!("fpu: {}", if enabled { "enabled (CPACR CP10/CP11 full access)" } else { "NOT enabled" });
    enabled
}

/// Prints a run's result as report lines ([`ttwr_loop::report`]); true on success.
pub fn report<F: ReportLines, T: ReportReal>(result: &Result<F, LoopError<T>>) -> bool {
    match result {
        Ok(state) => {
            hprintln!("{}", state.readable());
            hprintln!("{}", state.exact());
            true
        }
        Err(error) => {
            hprintln!("{}", ErrorLine(T::NAME, error));
            false
        }
    }
}

/// Checks the FPU, runs `single` (the f32 scenario) and `double` (the f64 one), reports both
/// and exits: status 0 only if everything succeeded.
pub fn run_and_report<A, B>(single: &A, double: &B) -> !
where
    A: LoopScenario<Loop: SampledLoop<Final: ReportLines>>,
    B: LoopScenario<Loop: SampledLoop<Final: ReportLines>>,
{
    let fpu = check_fpu();
    let single = report(&run(single));
    let double = report(&run(double));
    finish(fpu && single && double)
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    hprintln!("panic: {}", info);
    exit(false)
}

// Without these, a fault would spin in cortex-m-rt's default handler until the caller's
// timeout; reporting it ends the run at once with the faulting address. cortex-m-rt requires
// both handlers to be declared `unsafe`.
#[allow(unsafe_code)]
#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    hprintln!("hard fault: pc={:#010x} lr={:#010x}", frame.pc(), frame.lr());
    exit(false)
}

#[allow(unsafe_code)]
#[exception]
unsafe fn DefaultHandler(irqn: i16) {
    hprintln!("unexpected exception or interrupt {}", irqn);
    exit(false)
}

/// The pieces of the footprint binaries: the same inputs and output digest with and without the
/// controller, so that the difference of their section sizes is the controller's footprint.
pub mod footprint {
    use super::finish;
    use core::hint::black_box;
    use cortex_m_semihosting::hprintln;
    use ttwr_core::dynamic_control::{Controller, ControllerConfig, ControllerKind, SampledController};
    use ttwr_core::flat::{PaperPath, Trajectory};
    use ttwr_core::math::lit;
    use ttwr_core::robust::{RobustConfig, RobustController};
    use ttwr_core::{Configuration, Velocity};
    use ttwr_loop::{IdealLoopScenario, ReportReal};

    /// A sample (t, q, u) hidden from the optimiser, so that nothing is evaluated at compile time.
    pub fn inputs<T: ReportReal>() -> (T, Configuration<T>, Velocity<T>) {
        let q0 = IdealLoopScenario::<T>::paper_ideal().q0;
        black_box((lit(0.5), q0, Velocity::new(lit(0.02), lit(0.3))))
    }

    /// Folds bit patterns into one word, so that the values must be computed and cannot be
    /// discarded.
    pub fn digest<T: ReportReal>(values: impl IntoIterator<Item = T>) -> u64 {
        values.into_iter().fold(0, |acc, v| acc.rotate_left(7) ^ v.to_bits_u64())
    }

    /// [`inputs`] of type `T`, digested: footprint-none prints this for both types, a controller
    /// binary for the type its controller does not run, so that only the controller differs
    /// between footprint-none and the others. Always inlined, like the code it stands for in the
    /// controller binaries, so that the frame is the same in all of them.
    #[inline(always)]
    pub fn inputs_digest<T: ReportReal>() -> u64 {
        let (t, q, u) = inputs::<T>();
        digest(core::iter::once(t).chain(q.iter().copied()).chain(u.iter().copied()))
    }

    /// The end of every footprint binary: prints `{name}: {first:016x} {second:016x}` and exits
    /// with success, or `{name}: controller error` and failure if `first` is `None`. Always
    /// inlined, so that each binary's frame is its own `main`, as without the shared code.
    #[inline(always)]
    pub fn print_and_finish(name: &str, first: Option<u64>, second: u64) -> ! {
        let Some(first) = first else {
            hprintln!("{}: controller error", name);
            finish(false)
        };
        hprintln!("{}: {:016x} {:016x}", name, first, second);
        finish(true)
    }

    /// One sampled RAFLDC update (Ts = 1 ms as in paper-ideal, γ̂ = 0) on [`inputs`], digested;
    /// `None` on error.
    pub fn controller_digest<T: ReportReal>() -> Option<u64> {
        let (t, q, u) = inputs::<T>();
        let config = ControllerConfig::<T>::paper(ControllerKind::rafldc_sat());
        let controller = Controller::new(config, Trajectory::Paper(PaperPath::default())).ok()?;
        let mut sampled = SampledController::new(controller, lit(0.001), nalgebra::Vector4::zeros()).ok()?;
        let out = sampled.step(t, &q, &u).ok()?;
        Some(digest(out.tau.iter().copied().chain(sampled.gamma_hat().iter().copied())))
    }

    /// Two robust updates (Ts = 33 ms as in paper-case1) on [`inputs`] (u read as ν) and on a
    /// second sample one period later, digested; `None` on error. Two, so that the observer's
    /// correction, which needs a previous sample, is part of the code.
    pub fn robust_digest<T: ReportReal>() -> Option<u64> {
        let (t, q, nu) = inputs::<T>();
        let period: T = lit(0.033);
        let controller =
            RobustController::new(RobustConfig::paper(period), Trajectory::Paper(PaperPath::default()))
                .ok()?;
        let mut state = controller.initial_state();
        controller.step(&mut state, t, &q, &nu).ok()?;
        let (t2, q2, nu2) = black_box((t + period, q, nu * lit::<T>(1.01)));
        let out = controller.step(&mut state, t2, &q2, &nu2).ok()?;
        Some(digest(out.tau.iter().copied().chain(state.observer().estimate_nm().iter().copied())))
    }
}
