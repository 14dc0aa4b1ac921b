//! The paper-ideal RAFLDC loop as the benchmark sees it: its update's stages and the float
//! functions the controller calls.

use core::fmt;
use ttwr_core::dynamic_control::ControlOutput;
use ttwr_core::dynamics::Reduced;
use ttwr_core::math::lit;
use ttwr_core::{Configuration, Error, Velocity};
use ttwr_loop::{ClosedLoop, IdealLoopScenario, LoopController, ReportReal, SampledLoop};

use super::{BenchLoop, time_reference};
use crate::measure::{Stats, Timer};
use cortex_m_semihosting::hprintln;

impl<T: ReportReal> BenchLoop for ClosedLoop<T> {
    const TAG: &'static str = "";
    /// The rest is ε, the torque sums, ‖q‖, ‖u‖, ‖Ṡ‖ and dγ̂/dt.
    const STAGE_NAMES: &'static [&'static str] = &["reference", "kinematic-law", "reduced-model+dagger"];
    const PLANT_STEPS_WORD: &'static str = "RK4 step(s)";
    /// Every RAFLDC update takes the same path, the first one included.
    const WARM_UP_PERIODS: u32 = 0;

    type Parts<'a> = &'a mut LoopController<T>;

    fn parts(&mut self) -> &mut LoopController<T> {
        self.controller_mut()
    }

    fn timed_update(
        controller: &mut LoopController<T>,
        t: T,
        q: &Configuration<T>,
        u: &Velocity<T>,
    ) -> Result<ControlOutput<T>, Error> {
        controller.step(t, q, u)
    }

    type Scenario = IdealLoopScenario<T>;

    fn scenario() -> IdealLoopScenario<T> {
        IdealLoopScenario::paper_ideal()
    }

    fn plant_steps(scenario: &IdealLoopScenario<T>) -> u32 {
        scenario.substeps
    }

    fn time_stages(&self, timer: &Timer, stages: &mut [Stats]) {
        let (t, q, u) = self.measurement();
        let controller = self.controller().controller();
        let Some((reference, law)) = time_reference(timer, &mut stages[0], t, |t| controller.reference(t))
        else {
            return;
        };
        let (_, instructions) = timer.count((reference, q, u), |(r, q, u)| law.evaluate(&r, &q, &u));
        stages[1].add(instructions);
        let model = controller.model();
        let (_, instructions) = timer.count((q, u), |(q, u)| Reduced::new(model, &q, &u).map(|r| r.dagger()));
        stages[2].add(instructions);
    }

    fn write_sizes(f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "controller state {} B, output {} B",
            core::mem::size_of::<LoopController<T>>(),
            core::mem::size_of::<ControlOutput<T>>()
        )
    }

    fn after_timed_run(timer: &Timer) {
        float_function_costs::<T>(timer);
    }
}

/// Mean instructions of the float functions the controller calls, through the same
/// nalgebra/libm paths, over 256 arguments spread like the loop's (angles up to ±4, lengths
/// around 1).
fn float_function_costs<T: ReportReal>(timer: &Timer) {
    let mut stats = [Stats::default(); 5];
    for i in 0..256_u32 {
        let x: T = lit::<T>(f64::from(i) / 32.0 - 4.0) + lit(0.01);
        let y: T = lit::<T>(f64::from(i % 17) / 8.0 - 1.0) + lit(0.003);
        let samples = [
            timer.count(x, |x| x.sin_cos()).1,
            timer.count(x * x, |x| x.sqrt()).1,
            timer.count((y, x), |(y, x)| y.atan2(x)).1,
            timer.count(x, |x| x.atan()).1,
            timer.count(x, |x| x.ceil()).1,
        ];
        for (stat, instructions) in stats.iter_mut().zip(samples) {
            stat.add(instructions);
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
