//! The robust paper-case1 loop as the benchmark sees it: its update's stages.

use core::fmt;
use nalgebra::Vector2;
use ttwr_core::dynamics::ReducedNu;
use ttwr_core::kinematics::{Trig, u_from_nu_matrix};
use ttwr_core::math::lit;
use ttwr_core::robust::{RobustOutput, RobustState};
use ttwr_core::{Configuration, Error};
use ttwr_loop::robust::{RobustLoop, RobustLoopController, RobustScenario};
use ttwr_loop::{ReportReal, SampledLoop};

use super::{BenchLoop, time_reference};
use crate::measure::{Stats, Timer};

impl<T: ReportReal> BenchLoop for RobustLoop<T> {
    const TAG: &'static str = "robust ";
    /// The rest is the observer's correction and record, the supervisor, the two 2×2 inverses
    /// (B̄ν, J), ν_c and ν̇_c, the torque sums and the allocation.
    const STAGE_NAMES: &'static [&'static str] =
        &["reference", "kinematic-law", "nu-model", "observer-gains"];
    const PLANT_STEPS_WORD: &'static str = "RK4 steps";
    /// The second update is the first that runs the observer's correction (it needs a previous
    /// sample).
    const WARM_UP_PERIODS: u32 = 1;

    type Parts<'a> = (&'a RobustLoopController<T>, &'a mut RobustState<T>);

    fn parts(&mut self) -> (&RobustLoopController<T>, &mut RobustState<T>) {
        self.controller_mut()
    }

    fn timed_update(
        (controller, state): (&RobustLoopController<T>, &mut RobustState<T>),
        t: T,
        q: &Configuration<T>,
        nu: &Vector2<T>,
    ) -> Result<RobustOutput<T>, Error> {
        controller.step(state, t, q, nu)
    }

    type Scenario = RobustScenario<T>;

    fn scenario() -> RobustScenario<T> {
        RobustScenario::paper_case1()
    }

    fn plant_steps(scenario: &RobustScenario<T>) -> u32 {
        scenario.substeps
    }

    fn time_stages(&self, timer: &Timer, stages: &mut [Stats]) {
        let (t, q, nu) = self.measurement();
        let (controller, state) = self.controller();
        let Some((reference, law)) = time_reference(timer, &mut stages[0], t, |t| controller.reference(t))
        else {
            return;
        };
        let model = controller.model();
        // Trig::new(q) and u = J(ψ)·ν are part of it: the update computes them for the law.
        let (_, instructions) = timer.count((reference, q, nu), |(r, q, nu)| {
            let trig = Trig::new(&q);
            let u = u_from_nu_matrix(model, &trig) * nu;
            law.evaluate_trig(&r, &q, &trig, &u)
        });
        stages[1].add(instructions);
        let trig = Trig::new(&q);
        let (_, instructions) = timer.count((trig, nu), |(trig, nu)| ReducedNu::from_trig(model, &trig, &nu));
        stages[2].add(instructions);
        let observer = *state.observer();
        let (_, instructions) = timer.count(lit::<T>(0.033), |h| observer.gains_for_period(h));
        stages[3].add(instructions);
    }

    fn write_sizes(f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "controller {} B, state {} B, output {} B, loop {} B",
            core::mem::size_of::<RobustLoopController<T>>(),
            core::mem::size_of::<RobustState<T>>(),
            core::mem::size_of::<RobustOutput<T>>(),
            core::mem::size_of::<RobustLoop<T>>()
        )
    }
}
