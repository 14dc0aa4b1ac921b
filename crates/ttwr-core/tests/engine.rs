//! The engine of the closed loops (`closed_loop::engine::drive`) on a toy system, the scalar
//! plant ẋ = −x + u with u = −g·x held between samples, whose hooks log every call: the sample
//! schedule, the zero-order hold, the last sample, where each kind of failure ends the run and
//! what the end reports.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use core::num::NonZeroU64;

use ttwr_core::closed_loop::engine::{Driven, LoopSystem, Stop, drive};
use ttwr_core::closed_loop::{FailureCause, FailureStage, RunFailure, Timing};
use ttwr_core::error::Error;
use ttwr_core::integrate::StepTimes;
use ttwr_core::plant::Divergence;

/// What the toy's hooks saw, in order.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Call {
    Begin(u64),
    Sample(u64),
    Record(u64, f64),
    Advance(u64, StepTimes<f64>),
}

#[derive(Default)]
struct Toy {
    gain: f64,
    calls: Vec<Call>,
    fail_sample_at: Option<u64>,
    fail_record_at: Option<u64>,
    observer_error_at: Option<u64>,
    diverge_above: Option<f64>,
}

impl LoopSystem<f64> for Toy {
    type State = f64;
    type Step = u64;
    /// The held input.
    type Held = f64;
    type Error = &'static str;

    fn begin(&mut self, k: u64, _t: f64, _x: &f64) -> Result<u64, Stop<f64, &'static str>> {
        self.calls.push(Call::Begin(k));
        Ok(k)
    }

    fn sample(&mut self, k: u64, t: f64, x: &f64, step: &u64) -> Result<f64, Stop<f64, &'static str>> {
        assert_eq!(*step, k);
        self.calls.push(Call::Sample(k));
        if self.fail_sample_at == Some(k) {
            return Err(Stop::Failed(RunFailure::at(t, FailureCause::Controller(Error::HitchAngleLimit))));
        }
        Ok(-self.gain * x)
    }

    fn record(
        &mut self,
        k: u64,
        t: f64,
        _x: &f64,
        _step: &u64,
        held: &f64,
    ) -> Result<(), Stop<f64, &'static str>> {
        if self.observer_error_at == Some(k) {
            return Err(Stop::Observer("disk full"));
        }
        if self.fail_record_at == Some(k) {
            return Err(Stop::Failed(RunFailure::at(t, FailureCause::Reference(Error::HitchAngleLimit))));
        }
        self.calls.push(Call::Record(k, *held));
        Ok(())
    }

    fn advance(
        &mut self,
        times: &StepTimes<f64>,
        dt: f64,
        x: &f64,
        step: &u64,
        held: &f64,
    ) -> Result<f64, Stop<f64, &'static str>> {
        self.calls.push(Call::Advance(*step, *times));
        // Forward Euler of ẋ = −x + u: the engine does not integrate, the system does.
        Ok(x + dt * (-x + held))
    }

    fn diverged(&self, x: &f64) -> Option<Divergence<f64>> {
        self.diverge_above.filter(|limit| x.abs() > *limit).map(Divergence::Position)
    }
}

const TIMING: Timing<f64> = Timing { dt_s: 0.1, steps: 10 };

fn three() -> NonZeroU64 {
    NonZeroU64::new(3).unwrap()
}

/// x after n Euler steps with the input held from the samples every 3 steps, as the engine
/// should drive it.
fn by_hand(gain: f64, x0: f64, n: u64) -> (f64, Vec<f64>) {
    let (mut x, mut u, mut held) = (x0, 0.0, Vec::new());
    for k in 0..n {
        if k % 3 == 0 {
            u = -gain * x;
        }
        held.push(u);
        x += 0.1 * (-x + u);
    }
    (x, held)
}

#[test]
fn samples_every_per_sample_steps_holds_in_between_and_records_the_last_instant() {
    let mut toy = Toy { gain: 2.0, ..Toy::default() };
    let end = drive(&mut toy, &TIMING, three(), 1.0).unwrap();
    let samples: Vec<u64> =
        toy.calls.iter().filter_map(|c| if let Call::Sample(k) = c { Some(*k) } else { None }).collect();
    assert_eq!(samples, [0, 3, 6, 9]);
    let records: Vec<(u64, f64)> = toy
        .calls
        .iter()
        .filter_map(|c| if let Call::Record(k, u) = c { Some((*k, *u)) } else { None })
        .collect();
    assert_eq!(records.len(), 11, "every step 0..=10 recorded, the last instant too");
    let (x10, held) = by_hand(2.0, 1.0, 10);
    for (k, u) in &records[..10] {
        assert_eq!(*u, held[*k as usize], "step {k} holds the last sample's input");
    }
    assert_eq!(end, Driven { failure: None, t_end_s: TIMING.time_s(10), state: x10, steps_done: 10 });
    // The order of one step: begin, (sample), record, advance; the last one is not advanced.
    assert_eq!(&toy.calls[..4], &[Call::Begin(0), Call::Sample(0), Call::Record(0, -2.0), toy.calls[3]]);
    assert!(matches!(toy.calls.last(), Some(Call::Record(10, _))));
    assert_eq!(toy.calls.iter().filter(|c| matches!(c, Call::Advance(..))).count(), 10);
}

#[test]
fn the_step_times_are_the_grids_by_default() {
    let mut toy = Toy { gain: 1.0, ..Toy::default() };
    drive(&mut toy, &TIMING, NonZeroU64::MIN, 1.0).unwrap();
    for c in &toy.calls {
        if let Call::Advance(k, times) = c {
            assert_eq!(times.start_s, TIMING.time_s(*k));
            assert_eq!(times.mid_s, TIMING.time_s(*k) + 0.5 * TIMING.dt_s);
            // t_{k+1} = (k + 1)·dt, not t_k + dt (5·0.1 + 0.1 ≠ 6·0.1 in binary).
            assert_eq!(times.end_s, TIMING.time_s(k + 1));
        }
    }
    assert_ne!(
        TIMING.time_s(5) + 0.1,
        TIMING.time_s(6),
        "the grid's point is made on a step where it matters"
    );
}

#[test]
fn a_failed_sample_ends_the_run_before_its_record_with_the_state_it_arose_in() {
    let mut toy = Toy { gain: 2.0, fail_sample_at: Some(6), ..Toy::default() };
    let end = drive(&mut toy, &TIMING, three(), 1.0).unwrap();
    let failure = end.failure.unwrap();
    assert_eq!((failure.t_s, failure.stage), (TIMING.time_s(6), FailureStage::Sample));
    assert_eq!(failure.error(), Some(Error::HitchAngleLimit));
    assert_eq!(end.steps_done, 6);
    assert_eq!(end.t_end_s, TIMING.time_s(5), "the last step recorded");
    assert_eq!(end.state, by_hand(2.0, 1.0, 6).0);
    assert!(!toy.calls.iter().any(|c| matches!(c, Call::Record(6, _))));
}

#[test]
fn a_failed_record_ends_the_run_at_its_step() {
    let mut toy = Toy { gain: 2.0, fail_record_at: Some(4), ..Toy::default() };
    let end = drive(&mut toy, &TIMING, three(), 1.0).unwrap();
    assert_eq!(end.failure.unwrap().t_s, TIMING.time_s(4));
    assert_eq!((end.steps_done, end.t_end_s), (4, TIMING.time_s(3)));
}

#[test]
fn the_observers_error_is_the_callers_and_stops_the_run() {
    let mut toy = Toy { gain: 2.0, observer_error_at: Some(2), ..Toy::default() };
    assert_eq!(drive(&mut toy, &TIMING, three(), 1.0), Err("disk full"));
    assert!(!toy.calls.iter().any(|c| matches!(c, Call::Begin(3))));
}

#[test]
fn a_diverged_step_end_fails_at_that_end_with_the_state_before_it() {
    // Unstable: u = +3x makes ẋ = 2x; x = 1 grows by 1.2 a step and passes 2 after step 3 → 4.
    let mut toy = Toy { gain: -3.0, diverge_above: Some(2.0), ..Toy::default() };
    let end = drive(&mut toy, &TIMING, NonZeroU64::MIN, 1.0).unwrap();
    let failure = end.failure.unwrap();
    assert_eq!(failure.cause, FailureCause::Diverged(Divergence::Position(2.0)));
    assert_eq!(failure.stage, FailureStage::Sample);
    assert_eq!(failure.t_s, TIMING.time_s(4), "the end of the step that left the limits");
    assert_eq!(end.steps_done, 4, "that step counts as integrated");
    assert_eq!(end.t_end_s, TIMING.time_s(3));
    assert!((end.state - 1.2f64.powi(3)).abs() < 1e-12 && end.state <= 2.0);
}

#[test]
fn zero_steps_record_the_start_only() {
    let mut toy = Toy { gain: 1.0, ..Toy::default() };
    let end = drive(&mut toy, &Timing { dt_s: 0.1, steps: 0 }, three(), 0.5).unwrap();
    assert_eq!(toy.calls, [Call::Begin(0), Call::Sample(0), Call::Record(0, -0.5)]);
    assert_eq!(end, Driven { failure: None, t_end_s: 0.0, state: 0.5, steps_done: 0 });
}
