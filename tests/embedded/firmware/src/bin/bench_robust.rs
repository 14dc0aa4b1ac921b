//! The benchmark of the robust loop (scripts/bench-embedded.sh; run QEMU with
//! `-icount shift=0`): instructions per robust controller update and per plant period of the
//! paper-case1 loop at Ts = 33 ms in f32 and f64, and the stack depth of an update and of a
//! whole run.
//!
//! The timed loop is the robust paper-case1 loop, and its final state is reported in the same
//! lines as paper-case1-robust's, so the host can check that the timed computation is the
//! tested one.
#![no_std]
#![no_main]

use core::hint::black_box;
use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use nalgebra::Vector2;
use ttwr_core::closed_loop::{FailureCause, RunFailure};
use ttwr_core::dynamics::ReducedNu;
use ttwr_core::kinematic_law::{DomainLimits, KinematicGains, KinematicLaw};
use ttwr_core::kinematics::{Trig, u_from_nu_matrix};
use ttwr_core::math::lit;
use ttwr_core::robust::{RobustOutput, RobustState};
use ttwr_core::{Configuration, Error};
use ttwr_firmware::measure::{Calibration, Clock, StackProbe, Stats};
use ttwr_firmware::{check_fpu, finish, report_robust};
use ttwr_loop::robust::{RobustFinal, RobustLoop, RobustLoopController, RobustScenario, run_robust};
use ttwr_loop::{LoopError, ReportReal};

/// One robust controller update (reference, observer correction, supervisor, kinematic law,
/// ν-model, computed torque, allocation), as a control task would call it; not inlined, so that
/// it has a frame of its own for the stack probe.
#[inline(never)]
fn controller_step<T: ReportReal>(
    controller: &RobustLoopController<T>,
    state: &mut RobustState<T>,
    t: T,
    q: &Configuration<T>,
    nu: &Vector2<T>,
) -> Result<RobustOutput<T>, Error> {
    controller.step(state, t, q, nu)
}

/// The plant over one period (33 RK4 steps of 1 ms).
#[inline(never)]
fn plant_period<T: ReportReal>(closed: &mut RobustLoop<T>) -> Result<(), Error> {
    closed.advance()
}

/// A whole robust paper-case1 run.
#[inline(never)]
fn whole_run<T: ReportReal>() -> Result<RobustFinal<T>, LoopError<T>> {
    run_robust(&RobustScenario::paper_case1())
}

/// Where a robust update's instructions go: its big stages, timed separately on the same
/// inputs. The remainder is the observer's correction and record, the supervisor, the two 2×2
/// inverses (B̄ν, J), ν_c and ν̇_c, the torque sums and the allocation.
#[derive(Default)]
struct Breakdown {
    reference: Stats,
    kinematic_law: Stats,
    nu_model: Stats,
    observer_gains: Stats,
}

impl Breakdown {
    fn add<T: ReportReal>(&mut self, closed: &mut RobustLoop<T>, clock: &Clock, cal: &Calibration) {
        let (t, q, nu) = closed.measurement();
        let (controller, _) = closed.controller();
        let (reference, ticks) = clock.time(t, |t| controller.reference(t));
        self.reference.add(cal.instructions(ticks) as u32);
        let (Ok(reference), Ok(law)) =
            (reference, KinematicLaw::new(KinematicGains::default(), DomainLimits::default(), lit(0.17)))
        else {
            return;
        };
        let model = controller.model();
        // Trig::new(q) and u = J(ψ)·ν are part of it: the update computes them for the law.
        let (_, ticks) = clock.time((reference, q, nu), |(r, q, nu)| {
            let trig = Trig::new(&q);
            let u = u_from_nu_matrix(model, &trig) * nu;
            law.evaluate_trig(&r, &q, &trig, &u)
        });
        self.kinematic_law.add(cal.instructions(ticks) as u32);
        let trig = Trig::new(&q);
        let (_, ticks) = clock.time((trig, nu), |(trig, nu)| ReducedNu::from_trig(model, &trig, &nu));
        self.nu_model.add(cal.instructions(ticks) as u32);
        let (_, state) = closed.controller();
        let observer = *state.observer();
        let (_, ticks) = clock.time(lit::<T>(0.033), |h| observer.gains_for_period(h));
        self.observer_gains.add(cal.instructions(ticks) as u32);
    }

    fn print(&self, name: &str, total: &Stats) {
        let parts = self.reference.mean()
            + self.kinematic_law.mean()
            + self.nu_model.mean()
            + self.observer_gains.mean();
        hprintln!(
            "bench robust {} controller-update breakdown (mean): reference {} kinematic-law {} nu-model {} observer-gains {} rest {}",
            name,
            self.reference.mean(),
            self.kinematic_law.mean(),
            self.nu_model.mean(),
            self.observer_gains.mean(),
            total.mean().saturating_sub(parts)
        );
    }
}

/// The robust loop with the controller update and the plant period timed separately (and the
/// update's stages, [`Breakdown`]).
fn timed_run<T: ReportReal>(clock: &Clock, cal: &Calibration) -> bool {
    let scenario = RobustScenario::<T>::paper_case1();
    let setup = |error| report_robust::<T>(&Err(LoopError::Setup(error)));
    let stop = |period, t, cause| {
        report_robust::<T>(&Err(LoopError::Run { period, failure: RunFailure::at(t, cause) }))
    };
    let mut closed = match RobustLoop::new(&scenario) {
        Ok(closed) => closed,
        Err(error) => return setup(error),
    };
    let (mut control, mut plant, mut breakdown) = (Stats::default(), Stats::default(), Breakdown::default());
    for step in 0..scenario.control_steps {
        breakdown.add(&mut closed, clock, cal);
        let (t, q, nu) = closed.measurement();
        let (controller, state) = closed.controller();
        let (out, ticks) =
            clock.time((t, q, nu), |(t, q, nu)| controller_step(controller, state, t, &q, &nu));
        control.add(cal.instructions(ticks) as u32);
        match out {
            Ok(out) => closed.hold(&out),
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
        "bench robust {} controller-update instructions: mean {} min {} max {} (n = {})",
        name,
        control.mean(),
        control.min,
        control.max,
        control.count
    );
    breakdown.print(name, &control);
    hprintln!(
        "bench robust {} plant-period instructions: mean {} min {} max {} ({} RK4 steps)",
        name,
        plant.mean(),
        plant.min,
        plant.max,
        scenario.substeps
    );
    report_robust(&closed.state())
}

/// Stack bytes used below the caller by a robust update (the second one, which also runs the
/// observer's correction) and by a whole run.
fn stack_use<T: ReportReal>() -> bool {
    let Ok(mut closed) = RobustLoop::<T>::new(&RobustScenario::paper_case1()) else {
        return false;
    };
    if closed.step().is_err() {
        return false;
    }
    let (t, q, nu) = closed.measurement();
    let (controller, state) = closed.controller();
    let probe = StackProbe::paint();
    let sp = cortex_m::register::msp::read() as usize;
    let out = controller_step(black_box(controller), black_box(state), black_box(t), &q, &nu);
    let update = probe.depth_below(sp);
    let ok = black_box(out).is_ok();

    let probe = StackProbe::paint();
    let sp = cortex_m::register::msp::read() as usize;
    let state = black_box(whole_run::<T>());
    let whole = probe.depth_below(sp);

    match (update, whole) {
        (Some(update), Some(whole)) => {
            hprintln!(
                "bench robust {} stack bytes: controller-update {} whole-run {} (controller {} B, state {} B, output {} B, loop {} B)",
                T::NAME,
                update,
                whole,
                core::mem::size_of::<RobustLoopController<T>>(),
                core::mem::size_of::<RobustState<T>>(),
                core::mem::size_of::<RobustOutput<T>>(),
                core::mem::size_of::<RobustLoop<T>>()
            );
            ok && state.is_ok()
        }
        _ => {
            hprintln!("bench robust {} stack: deeper than the probe's window", T::NAME);
            false
        }
    }
}

#[entry]
fn main() -> ! {
    hprintln!("ttwr firmware: bench-robust (meaningful only under qemu -icount shift=0)");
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
