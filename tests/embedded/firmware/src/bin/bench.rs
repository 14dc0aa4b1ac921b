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
use ttwr_core::closed_loop::{FailureCause, RunFailure};
use ttwr_core::dynamic_control::ControlOutput;
use ttwr_core::dynamics::Reduced;
use ttwr_core::kinematic_law::{DomainLimits, KinematicGains, KinematicLaw};
use ttwr_core::math::lit;
use ttwr_core::{Configuration, Error, Velocity};
use ttwr_firmware::measure::{Calibration, Clock, StackProbe, Stats};
use ttwr_firmware::{check_fpu, finish, report};
use ttwr_loop::{ClosedLoop, FinalState, IdealLoopScenario, LoopController, LoopError, ReportReal, run};

/// One controller update (reference, kinematic law, RAFLDC, γ̂ Euler step), as a control task
/// would call it; not inlined, so that it has a frame of its own for the stack probe.
#[inline(never)]
fn controller_step<T: ReportReal>(
    controller: &mut LoopController<T>,
    t: T,
    q: &Configuration<T>,
    u: &Velocity<T>,
) -> Result<ControlOutput<T>, Error> {
    controller.step(t, q, u)
}

/// The plant over one period (the scenario's RK4 steps).
#[inline(never)]
fn plant_period<T: ReportReal>(closed: &mut ClosedLoop<T>) -> Result<(), Error> {
    closed.advance()
}

/// A whole paper-ideal run.
#[inline(never)]
fn whole_run<T: ReportReal>() -> Result<FinalState<T>, LoopError<T>> {
    run(&IdealLoopScenario::paper_ideal())
}

/// Where a controller update's instructions go: its three big stages, timed separately on the
/// same inputs (the remainder is ε, the torque sums, ‖q‖, ‖u‖, ‖Ṡ‖ and dγ̂/dt).
#[derive(Default)]
struct Breakdown {
    reference: Stats,
    kinematic_law: Stats,
    reduced_model: Stats,
}

impl Breakdown {
    fn add<T: ReportReal>(&mut self, closed: &mut ClosedLoop<T>, clock: &Clock, cal: &Calibration) {
        let (t, q, u) = closed.measurement();
        let controller = closed.controller_mut().controller();
        let (reference, ticks) = clock.time(t, |t| controller.reference(t));
        self.reference.add(cal.instructions(ticks) as u32);
        let (Ok(reference), Ok(law)) =
            (reference, KinematicLaw::new(KinematicGains::default(), DomainLimits::default(), lit(0.17)))
        else {
            return;
        };
        let (_, ticks) = clock.time((reference, q, u), |(r, q, u)| law.evaluate(&r, &q, &u));
        self.kinematic_law.add(cal.instructions(ticks) as u32);
        let model = controller.model();
        let (_, ticks) = clock.time((q, u), |(q, u)| Reduced::new(model, &q, &u).and_then(|r| r.dagger()));
        self.reduced_model.add(cal.instructions(ticks) as u32);
    }

    fn print(&self, name: &str, total: &Stats) {
        let parts = self.reference.mean() + self.kinematic_law.mean() + self.reduced_model.mean();
        hprintln!(
            "bench {} controller-update breakdown (mean): reference {} kinematic-law {} reduced-model+dagger {} rest {}",
            name,
            self.reference.mean(),
            self.kinematic_law.mean(),
            self.reduced_model.mean(),
            total.mean().saturating_sub(parts)
        );
    }
}

/// Mean instructions of the float functions the controller calls, through the same
/// nalgebra/libm paths, over 256 arguments spread like the loop's (angles up to ±4, lengths
/// around 1).
fn float_function_costs<T: ReportReal>(clock: &Clock, cal: &Calibration) {
    let mut stats = [Stats::default(); 5];
    for i in 0..256_u32 {
        let x: T = lit::<T>(f64::from(i) / 32.0 - 4.0) + lit(0.01);
        let y: T = lit::<T>(f64::from(i % 17) / 8.0 - 1.0) + lit(0.003);
        let samples = [
            clock.time(x, |x| x.sin_cos()).1,
            clock.time(x * x, |x| x.sqrt()).1,
            clock.time((y, x), |(y, x)| y.atan2(x)).1,
            clock.time(x, |x| x.atan()).1,
            clock.time(x, |x| x.ceil()).1,
        ];
        for (stat, ticks) in stats.iter_mut().zip(samples) {
            stat.add(cal.instructions(ticks) as u32);
        }
    }
    hprintln!(
        "bench {} float functions (mean): sin_cos {} sqrt {} atan2 {} atan {} ceil {}",
        T::NAME,
        stats[0].mean(),
        stats[1].mean(),
        stats[2].mean(),
        stats[3].mean(),
        stats[4].mean()
    );
}

/// The paper-ideal loop with the controller update and the plant period timed separately.
fn timed_run<T: ReportReal>(clock: &Clock, cal: &Calibration) -> bool {
    let scenario = IdealLoopScenario::<T>::paper_ideal();
    let setup = |error| report::<T>(&Err(LoopError::Setup(error)));
    let stop =
        |period, t, cause| report::<T>(&Err(LoopError::Run { period, failure: RunFailure::at(t, cause) }));
    let mut closed = match ClosedLoop::new(&scenario) {
        Ok(closed) => closed,
        Err(error) => return setup(error),
    };
    let (mut control, mut plant, mut breakdown) = (Stats::default(), Stats::default(), Breakdown::default());
    for step in 0..scenario.control_steps {
        breakdown.add(&mut closed, clock, cal);
        let (t, q, u) = closed.measurement();
        let controller = closed.controller_mut();
        let (out, ticks) = clock.time((t, q, u), |(t, q, u)| controller_step(controller, t, &q, &u));
        control.add(cal.instructions(ticks) as u32);
        match out {
            Ok(out) => closed.hold(out.tau),
            Err(error) => return stop(step, t, FailureCause::Controller(error)),
        }
        let (done, ticks) = clock.time(&mut closed, plant_period);
        plant.add(cal.instructions(ticks) as u32);
        if let Err(error) = done {
            return stop(step, t, FailureCause::Plant(error));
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
    breakdown.print(name, &control);
    hprintln!(
        "bench {} plant-period instructions: mean {} min {} max {} ({} RK4 step(s))",
        name,
        plant.mean(),
        plant.min,
        plant.max,
        scenario.substeps
    );
    float_function_costs::<T>(clock, cal);
    report(&closed.state())
}

/// Stack bytes used below the caller by a controller update and by a whole run.
fn stack_use<T: ReportReal>() -> bool {
    let Ok(mut closed) = ClosedLoop::<T>::new(&IdealLoopScenario::paper_ideal()) else {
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
