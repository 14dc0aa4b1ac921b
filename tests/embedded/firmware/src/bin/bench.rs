//! The benchmark (scripts/bench-embedded.sh; run QEMU with `-icount shift=0`): instructions per
//! controller update and per plant period of the paper-ideal loop in f32 and f64, and the stack
//! depth of a controller update and of a whole run.
//!
//! The timed loop is the paper-ideal loop, and its final state is reported in the same lines as
//! paper-ideal's, so the host can check that the timed computation is the tested one.
#![no_std]
#![no_main]

use core::hint::black_box;
use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use ttwr_core::dynamic_control::ControlOutput;
use ttwr_core::{Config, Error, Velocity};
use ttwr_firmware::measure::{Calibration, Clock, StackProbe, Stats};
use ttwr_firmware::{check_fpu, finish, report};
use ttwr_loop::{ClosedLoop, FinalState, LoopController, LoopError, Real, Scenario, Stage, run};

/// One controller update (reference, kinematic law, RAFLDC, γ̂ Euler step), as a control task
/// would call it; not inlined, so that it has a frame of its own for the stack probe.
#[inline(never)]
fn controller_step<T: Real>(
    controller: &mut LoopController<T>,
    t: T,
    q: &Config<T>,
    u: &Velocity<T>,
) -> Result<ControlOutput<T>, Error> {
    controller.step(t, q, u)
}

/// The plant over one period (33 RK4 steps).
#[inline(never)]
fn plant_period<T: Real>(closed: &mut ClosedLoop<T>) -> Result<(), Error> {
    closed.advance()
}

/// A whole paper-ideal run.
#[inline(never)]
fn whole_run<T: Real>() -> Result<FinalState<T>, LoopError> {
    run(&Scenario::paper_ideal())
}

/// The paper-ideal loop with the controller update and the plant period timed separately.
fn timed_run<T: Real>(clock: &Clock, cal: &Calibration) -> bool {
    let scenario = Scenario::<T>::paper_ideal();
    let fail = |step, stage, error| report::<T>(&Err(LoopError { step, stage, error }));
    let mut closed = match ClosedLoop::new(&scenario) {
        Ok(closed) => closed,
        Err(error) => return fail(0, Stage::Setup, error),
    };
    let (mut control, mut plant) = (Stats::default(), Stats::default());
    for step in 0..scenario.control_steps {
        let (t, q, u) = black_box(closed.measurement());
        let (out, ticks) = clock.time(|| controller_step(closed.controller_mut(), t, &q, &u));
        control.add(cal.instructions(ticks) as u32);
        match out {
            Ok(out) => closed.hold(out.tau),
            Err(error) => return fail(step, Stage::Control, error),
        }
        let (done, ticks) = clock.time(|| plant_period(&mut closed));
        plant.add(cal.instructions(ticks) as u32);
        if let Err(error) = done {
            return fail(step, Stage::Plant, error);
        }
    }
    let name = T::NAME;
    hprintln!(
        "bench {} controller-update instructions: mean {} min {} max {} (n = {})",
        name,
        control.mean(),
        control.min,
        control.max,
        control.count
    );
    hprintln!(
        "bench {} plant-period instructions: mean {} min {} max {} (33 RK4 steps)",
        name,
        plant.mean(),
        plant.min,
        plant.max
    );
    report(&closed.state())
}

/// Stack bytes used below the caller by a controller update and by a whole run.
fn stack_use<T: Real>() -> bool {
    let Ok(mut closed) = ClosedLoop::<T>::new(&Scenario::paper_ideal()) else {
        return false;
    };
    let (t, q, u) = closed.measurement();
    let probe = StackProbe::paint();
    let sp = cortex_m::register::msp::read() as usize;
    let out = controller_step(black_box(closed.controller_mut()), black_box(t), &q, &u);
    let update = probe.depth_below(sp);
    let ok = black_box(out).is_ok();

    let probe = StackProbe::paint();
    let sp = cortex_m::register::msp::read() as usize;
    let state = black_box(whole_run::<T>());
    let whole = probe.depth_below(sp);

    match (update, whole) {
        (Some(update), Some(whole)) => {
            hprintln!(
                "bench {} stack bytes: controller-update {} whole-run {} (controller state {} B, output {} B)",
                T::NAME,
                update,
                whole,
                core::mem::size_of::<LoopController<T>>(),
                core::mem::size_of::<ControlOutput<T>>()
            );
            ok && state.is_ok()
        }
        _ => {
            hprintln!("bench {} stack: deeper than the probe's window", T::NAME);
            false
        }
    }
}

#[entry]
fn main() -> ! {
    hprintln!("ttwr firmware: bench (meaningful only under qemu -icount shift=0)");
    let fpu = check_fpu();
    let Some(peripherals) = cortex_m::Peripherals::take() else {
        hprintln!("core peripherals already taken");
        finish(false)
    };
    let clock = Clock::start(peripherals.SYST);
    let cal = Calibration::measure(&clock);
    hprintln!(
        "calibration: {} instructions in {} SysTick ticks; timing overhead {} ticks",
        cal.instructions,
        cal.ticks,
        cal.overhead_ticks
    );
    let single = timed_run::<f32>(&clock, &cal);
    let double = timed_run::<f64>(&clock, &cal);
    let stack = stack_use::<f32>() & stack_use::<f64>();
    finish(fpu && single && double && stack)
}
