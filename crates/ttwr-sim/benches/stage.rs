//! Criterion benchmarks of the parts of one closed-loop RK4 step of the 50 s `paper-ideal` FLDC
//! run (docs/performance.md counts what each evaluates): the reference at one instant (two per
//! step), the state's trigonometry (in full at a step's start, shifted from it at the three later
//! stages), the FLDC law on a shared reference and trigonometry, and the
//! plant's ν-form rates (one of each per stage, four stages per step). Inputs are taken along
//! the run itself, so that the branches are the ones a run takes.

#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Vector2, Vector4};
use std::hint::black_box;
use ttwr_core::kinematics::Trig;
use ttwr_core::plant::Plant;
use ttwr_core::plant::PlantState;
use ttwr_sim::record::{SampleRecord, Sink};
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::{ControllerChoice, Mode, Simulation};

/// Every 100th plant state of the run, with its time.
#[derive(Default)]
struct States(Vec<(f64, SampleRecord)>);

impl Sink for States {
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), ttwr_sim::SimError> {
        if r.step.is_multiple_of(100) {
            self.0.push((r.t_s, *r));
        }
        Ok(())
    }
}

fn benches(c: &mut Criterion) {
    let scenario = builtin("paper-ideal").unwrap();
    let sim = Simulation::new(&scenario, ControllerChoice::Fldc, Mode::Continuous).unwrap();
    let mut states = States::default();
    sim.run(&mut states).unwrap();
    let states = states.0;
    let controller = sim.controller();
    let plant = sim.plant();
    let refs: Vec<_> = states.iter().map(|(t, _)| controller.reference(*t).unwrap()).collect();
    let n = states.len();
    let mut group = c.benchmark_group("paper_ideal_fldc_stage_parts");
    let mut i = 0;
    // A compare, not `%`: an integer division would cost as much as a small part.
    let mut next = || {
        i += 1;
        if i == n {
            i = 0;
        }
        i
    };
    group.bench_function("reference_at", |b| b.iter(|| controller.reference(black_box(states[next()].0))));
    group.bench_function("trig", |b| b.iter(|| Trig::new(black_box(&states[next()].1.q))));
    // A later stage's trigonometry from the step's start: the angles 0.5 ms of the run's rates
    // away (the next recorded state is 100 steps on; a hundredth of the way there is one step).
    let shifted: Vec<_> = (0..n)
        .map(|k| {
            let (q, q_next) = (states[k].1.q, states[(k + 1) % n].1.q);
            (q, Trig::new(&q), q + (q_next - q) * 0.005)
        })
        .collect();
    group.bench_function("trig_shifted", |b| {
        b.iter(|| {
            let (q, trig, q_stage) = &shifted[next()];
            black_box(trig).shifted(q, black_box(q_stage))
        })
    });
    group.bench_function("fldc_update_with", |b| {
        b.iter(|| {
            let k = next();
            let q = states[k].1.q;
            controller.update_with(&refs[k], black_box(&q), &Trig::new(&q), &states[k].1.u, &Vector4::zeros())
        })
    });
    group.bench_function("plant_rates", |b| {
        let ctx = plant.context(0.0);
        b.iter(|| {
            let k = next();
            let q = states[k].1.q;
            let state = PlantState { q, nu: Vector2::new(states[k].1.u[0], states[k].1.u[1]) };
            // The core's interface: the trigonometry comes from the stage (shared with the law).
            let trig = Trig::new(&q);
            Plant::rates(plant, &ctx, states[k].0, black_box(&state), &trig, &states[k].1.tau_applied)
        })
    });
    group.finish();
}

criterion_group!(stage_benches, benches);
criterion_main!(stage_benches);
