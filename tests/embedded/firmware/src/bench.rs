//! The benchmark harness (scripts/bench-embedded.sh; meaningful only under QEMU's
//! `-icount shift=0`), shared by the `bench` (paper-ideal RAFLDC) and `bench-robust`
//! (paper-case1 robust) binaries: instructions per controller update and per plant period in
//! f32 and f64, the update's stages ([`BenchLoop::time_stages`]), and the stack depth of an
//! update and of a whole run.
//!
//! The timed loop is the tested loop ([`SampledLoop`]), and its final state is reported in the
//! same lines as the tested firmware's, so the host can check that the timed computation is the
//! tested one.

mod ideal;
mod robust;

use core::fmt;
use core::hint::black_box;
use cortex_m_semihosting::hprintln;
use ttwr_core::Configuration;
use ttwr_core::Error;
use ttwr_core::closed_loop::FailureCause;
use ttwr_core::kinematic_law::{DomainLimits, KinematicGains, KinematicLaw};
use ttwr_core::math::lit;
use ttwr_core::reference::Reference;
use ttwr_loop::report::ReportLines;
use ttwr_loop::{LoopError, LoopScenario, ReportReal, SampledLoop, run};

use crate::measure::{StackProbe, Stats, Timer, spin};
use crate::{check_fpu, finish, report};

/// The most stages a loop's breakdown has.
const MAX_STAGES: usize = 4;

/// A loop the harness can benchmark: what differs between the two loops' benchmarks.
pub trait BenchLoop: SampledLoop<Final: ReportLines> {
    /// What its lines say after `bench ` and before the float type: `""` or `"robust "`.
    const TAG: &'static str;
    /// The names of its update's stages ([`BenchLoop::time_stages`]), at most [`MAX_STAGES`].
    const STAGE_NAMES: &'static [&'static str];
    /// How its plant-period line words the RK4 steps per period.
    const PLANT_STEPS_WORD: &'static str;
    /// Sampling periods run before the stack probe's update (so that it takes the path of a
    /// steady-state update).
    const WARM_UP_PERIODS: u32;

    /// What the timed update needs of the loop: its controller (and the controller's state),
    /// borrowed apart from the rest, as a control task would hold them.
    type Parts<'a>
    where
        Self: 'a;

    /// Borrows [`BenchLoop::Parts`] out of the loop.
    fn parts(&mut self) -> Self::Parts<'_>;

    /// The update of [`SampledLoop::update`], called on the parts: so that the controller's step
    /// is compiled on its own, as a control task would call it, and not inlined into the loop's
    /// update (where the register allocation came out 7 instructions dearer in f32). The
    /// final-state check shows that it is the tested computation.
    ///
    /// # Errors
    /// The controller's error.
    fn timed_update(
        parts: Self::Parts<'_>,
        t: Self::Real,
        q: &Configuration<Self::Real>,
        velocity: &nalgebra::Vector2<Self::Real>,
    ) -> Result<Self::Output, Error>;

    /// The benchmarked scenario.
    type Scenario: LoopScenario<Loop = Self>;

    /// The benchmarked scenario at its start.
    fn scenario() -> Self::Scenario;

    /// RK4 steps of the plant per sampling period.
    fn plant_steps(scenario: &Self::Scenario) -> u32;

    /// Times the stages of an update on the current measurement, one sample into each of
    /// `stages` (in the order of [`BenchLoop::STAGE_NAMES`]).
    fn time_stages(&self, timer: &Timer, stages: &mut [Stats]);

    /// The sizes of its types, for the stack line (the text inside its parentheses).
    fn write_sizes(f: &mut fmt::Formatter<'_>) -> fmt::Result;

    /// Measurements printed after a timed run, before its final state (none by default).
    fn after_timed_run(_timer: &Timer) {}
}

/// The benchmark firmware's body: calibration, the timed runs and the stack depths in f32 and
/// f64, and the exit status. `name` is the binary's name, for the first line.
pub fn main<Single: BenchLoop<Real = f32>, Double: BenchLoop<Real = f64>>(name: &str) -> ! {
    hprintln!("ttwr firmware: {} (meaningful only under qemu -icount shift=0)", name);
    let fpu = check_fpu();
    let Some(peripherals) = cortex_m::Peripherals::take() else {
        hprintln!("core peripherals already taken");
        finish(false)
    };
    let timer = Timer::start(peripherals.SYST);
    let cal = timer.calibration();
    hprintln!(
        "calibration: {} instructions in {} SysTick ticks; timing overhead {} ticks",
        cal.instructions,
        cal.ticks,
        cal.overhead_ticks
    );
    let single = timed_run::<Single>(&timer);
    let double = timed_run::<Double>(&timer);
    let stack = stack_use::<Single>() & stack_use::<Double>();
    finish(fpu && single && double && stack)
}

/// One controller update, as a control task would call it; not inlined, so that it has a frame
/// of its own for the stack probe.
#[inline(never)]
fn controller_step<L: BenchLoop>(
    parts: L::Parts<'_>,
    t: L::Real,
    q: &Configuration<L::Real>,
    velocity: &nalgebra::Vector2<L::Real>,
) -> Result<L::Output, Error> {
    L::timed_update(parts, t, q, velocity)
}

/// One controller update on the current measurement, timed. Not inlined, so that the timed
/// stretch around the update's call is compiled on its own, free of the register pressure of the
/// benchmark loop around it (which cost one shuffle inside the stretch).
#[inline(never)]
fn timed_update<L: BenchLoop>(closed: &mut L, timer: &Timer) -> (Result<L::Output, Error>, u32) {
    let (t, q, velocity) = closed.measurement();
    let parts = closed.parts();
    timer.count((t, q, velocity), |(t, q, v)| controller_step::<L>(parts, t, &q, &v))
}

/// The plant over one period.
#[inline(never)]
fn plant_period<L: SampledLoop>(closed: &mut L) -> Result<(), Error> {
    closed.advance()
}

/// A whole run of the benchmarked scenario.
#[inline(never)]
fn whole_run<L: BenchLoop>() -> Result<L::Final, LoopError<L::Real>> {
    run(&L::scenario())
}

/// The loop with the controller update, its stages and the plant period timed separately.
fn timed_run<L: BenchLoop>(timer: &Timer) -> bool {
    let scenario = L::scenario();
    let mut closed = match scenario.build() {
        Ok(closed) => closed,
        Err(error) => return report::<L::Final, L::Real>(&Err(LoopError::Setup(error))),
    };
    let (mut control, mut plant) = (Stats::default(), Stats::default());
    let mut all_stages = [Stats::default(); MAX_STAGES];
    let stages = &mut all_stages[..L::STAGE_NAMES.len()];
    for step in 0..scenario.control_steps() {
        closed.time_stages(timer, stages);
        // A tick is 40 instructions, and a loop whose periods cost nearly the same number of
        // instructions would start every update at nearly the same phase of a tick, biasing the
        // mean by up to half a tick. Spinning 2 to 40 instructions (untimed) spreads the phase.
        spin(1 + step % 20);
        let t = closed.time_s();
        let (out, instructions) = timed_update(&mut closed, timer);
        control.add(instructions);
        match out {
            Ok(out) => closed.hold(&out),
            Err(error) => {
                return report::<L::Final, L::Real>(&Err(LoopError::at(
                    step,
                    t,
                    FailureCause::Controller(error),
                )));
            }
        }
        let (done, instructions) = timer.count(&mut closed, plant_period);
        plant.add(instructions);
        if let Err(error) = done {
            return report::<L::Final, L::Real>(&Err(LoopError::at(step, t, FailureCause::Plant(error))));
        }
    }
    let name = Name::of::<L>();
    hprintln!(
        "bench {} controller-update instructions: mean {} min {} max {} (n = {})",
        name,
        control.mean(),
        control.min,
        control.max,
        control.count
    );
    hprintln!("{}", Breakdown { name, names: L::STAGE_NAMES, stages, total: &control });
    hprintln!(
        "bench {} plant-period instructions: mean {} min {} max {} ({} {})",
        name,
        plant.mean(),
        plant.min,
        plant.max,
        L::plant_steps(&scenario),
        L::PLANT_STEPS_WORD
    );
    L::after_timed_run(timer);
    report(&closed.state())
}

/// Stack bytes used below the caller by a controller update and by a whole run.
fn stack_use<L: BenchLoop>() -> bool {
    let Ok(mut closed) = L::scenario().build() else {
        return false;
    };
    for _ in 0..L::WARM_UP_PERIODS {
        if closed.step().is_err() {
            return false;
        }
    }
    let (t, q, velocity) = closed.measurement();
    let probe = StackProbe::paint();
    let sp = cortex_m::register::msp::read() as usize;
    let out = controller_step::<L>(black_box(closed.parts()), black_box(t), &q, &velocity);
    let update = probe.depth_below(sp);
    let ok = black_box(out).is_ok();

    let probe = StackProbe::paint();
    let sp = cortex_m::register::msp::read() as usize;
    let state = black_box(whole_run::<L>());
    let whole = probe.depth_below(sp);

    let name = Name::of::<L>();
    match (update, whole) {
        (Some(update), Some(whole)) => {
            hprintln!(
                "bench {} stack bytes: controller-update {} whole-run {} ({})",
                name,
                update,
                whole,
                Sizes::<L>::new()
            );
            ok && state.is_ok()
        }
        _ => {
            hprintln!("bench {} stack: deeper than the probe's window", name);
            false
        }
    }
}

/// The first stage of both loops' breakdowns: times `reference` at `t` into `stage`, and builds
/// the kinematic law that the update evaluates next (with the controllers' default gains and
/// limits). `None` if either fails.
fn time_reference<T: ReportReal>(
    timer: &Timer,
    stage: &mut Stats,
    t: T,
    reference: impl FnOnce(T) -> Result<Reference<T>, Error>,
) -> Option<(Reference<T>, KinematicLaw<T>)> {
    let (reference, instructions) = timer.count(t, reference);
    stage.add(instructions);
    let law = KinematicLaw::new(KinematicGains::default(), DomainLimits::default(), lit(0.17));
    reference.ok().zip(law.ok())
}

/// A loop's name in its lines: its tag and float type (`f32`, `robust f64`). Not generic, so
/// that its formatting is in the flash once.
#[derive(Clone, Copy)]
struct Name {
    tag: &'static str,
    real: &'static str,
}

impl Name {
    fn of<L: BenchLoop>() -> Self {
        Self { tag: L::TAG, real: <L::Real as ReportReal>::NAME }
    }
}

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{}", self.tag, self.real)
    }
}

/// A loop's type sizes ([`BenchLoop::write_sizes`]).
struct Sizes<L>(core::marker::PhantomData<L>);

impl<L> Sizes<L> {
    fn new() -> Self {
        Self(core::marker::PhantomData)
    }
}

impl<L: BenchLoop> fmt::Display for Sizes<L> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        L::write_sizes(f)
    }
}

/// The breakdown line: each stage's mean and the rest of the update's mean.
struct Breakdown<'a> {
    name: Name,
    names: &'a [&'a str],
    stages: &'a [Stats],
    total: &'a Stats,
}

impl fmt::Display for Breakdown<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "bench {} controller-update breakdown (mean):", self.name)?;
        let mut parts = 0;
        for (name, stage) in self.names.iter().zip(self.stages) {
            write!(f, " {} {}", name, stage.mean())?;
            parts += stage.mean();
        }
        write!(f, " rest {}", self.total.mean().saturating_sub(parts))
    }
}
