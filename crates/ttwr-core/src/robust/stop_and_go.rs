//! `robust` on a reference in segments joined at stops (docs/robust.md, §9): the stop-and-go
//! form of [`RobustController`], on the same [`StopSchedule`] as FLDC / RAFLDC's
//! [`crate::stop_and_go::StopAndGo`] (docs/reverse.md, §4).
//!
//! Between stop windows the reference is the flat output's in the segment's direction (the
//! forward or the reverse controller, [`RobustController::with_direction`]); inside a window it
//! is the stop's pose at rest ([`crate::reference::Reference::standstill`]), where the kinematic
//! law commands exactly ν_c = 0 and the inner loop brakes the vehicle and holds it. One
//! [`RobustState`] runs through the whole manoeuvre:
//!
//! - the disturbance observer keeps running, at rest too: its measurement
//!   δ_k = τ_k − G·(ν_{k+1} − ν_k)/h − b needs no motion (G is regular at every ν and ψ), so at
//!   rest it neither winds up nor freezes, and its estimate — a torque-level disturbance, which
//!   does not care which way the wheels turn next — is kept across the cusp;
//! - the supervisor's mode is held through a window (the vehicle does not move there, so neither
//!   does the decision) and decided again from the first sample after it;
//! - the hitch-offset estimator is paused at rest (nothing to learn, nothing to forget) and keeps
//!   d̂0 across the cusp;
//! - the inertia estimate keeps running: its regressor vanishes at rest, so it does not move.

use nalgebra::{Vector2, Vector4};

use super::{RobustController, RobustOutput, RobustState, estimated_offset_m};
use crate::closed_loop::{Measurement, SampledControl, robust_update};
use crate::dynamic_control::ControlOutput;
use crate::error::Error;
use crate::flat::FlatOutput;
use crate::forward_reverse::StopWindow;
use crate::math::Real;
use crate::reference::{Direction, Reference, ReferencePose};
use crate::stop_and_go::{Stop, StopSchedule};
use crate::{Configuration, Torque};

/// `robust` on a reference in segments joined at up to `N` stops (one by default: the
/// forward-reverse manoeuvre). The stops live in a fixed array: no allocation.
#[derive(Debug, Clone, Copy)]
pub struct RobustStopAndGo<T, F, const N: usize = 1> {
    forward: RobustController<T, F>,
    reverse: RobustController<T, F>,
    schedule: StopSchedule<T, N>,
}

impl<T: Real, F: FlatOutput<T> + Clone> RobustStopAndGo<T, F> {
    /// Tracks `controller`'s flat output forward before `window`, at rest inside it and in
    /// reverse after it.
    ///
    /// # Errors
    /// As [`RobustStopAndGo::with_stops`].
    pub fn new(controller: RobustController<T, F>, window: StopWindow<T>) -> Result<Self, Error> {
        Self::with_stops(controller, Direction::Forward, &[Stop { window, after: Direction::Reverse }])
    }
}

impl<T: Real, F: FlatOutput<T> + Clone, const N: usize> RobustStopAndGo<T, F, N> {
    /// Tracks `controller`'s flat output in `initial` direction before the first of `stops`, at
    /// rest inside each stop's window and in the stop's `after` direction from its end to the
    /// next stop.
    ///
    /// # Errors
    /// As [`StopSchedule::new`].
    pub fn with_stops(
        controller: RobustController<T, F>,
        initial: Direction,
        stops: &[Stop<T>],
    ) -> Result<Self, Error> {
        let schedule = StopSchedule::new(initial, stops)?;
        let forward = controller.clone().with_direction(Direction::Forward);
        let reverse = controller.with_direction(Direction::Reverse);
        Ok(Self { forward, reverse, schedule })
    }
}

impl<T: Real, F: FlatOutput<T>, const N: usize> RobustStopAndGo<T, F, N> {
    /// The timetable of segments and stops.
    pub fn schedule(&self) -> &StopSchedule<T, N> {
        &self.schedule
    }

    /// The stops, in time order.
    pub fn stops(&self) -> &[Stop<T>] {
        self.schedule.stops()
    }

    /// The direction of travel at `t_s`: `None` inside a stop window (at rest).
    pub fn direction_at(&self, t_s: T) -> Option<Direction> {
        self.schedule.direction_at(t_s)
    }

    /// The controller of the segments in `direction`.
    pub fn controller(&self, direction: Direction) -> &RobustController<T, F> {
        match direction {
            Direction::Forward => &self.forward,
            Direction::Reverse => &self.reverse,
        }
    }

    /// A fresh state (the same for both directions: one state runs through the manoeuvre).
    pub fn initial_state(&self) -> RobustState<T> {
        self.forward.initial_state()
    }

    /// The reference at `t_s`: the segment's, or the stop's pose at rest.
    ///
    /// # Errors
    /// As [`Reference::at`].
    pub fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        match self.direction_at(t_s) {
            Some(d) => self.controller(d).reference(t_s),
            None => Ok(self.schedule.standstill(t_s)),
        }
    }

    /// The reference's pose at `t_s` (that of [`RobustStopAndGo::reference`], to the bit).
    ///
    /// # Errors
    /// As [`Reference::at`].
    pub fn reference_pose(&self, t_s: T) -> Result<ReferencePose<T>, Error> {
        match self.direction_at(t_s) {
            Some(d) => self.controller(d).reference_pose(t_s),
            None => Ok(self.schedule.standstill(t_s).pose()),
        }
    }

    /// One sample at `t_s` (as [`RobustController::step`]): the segment's controller between
    /// windows, the law at rest inside one, on the one `state`.
    ///
    /// # Errors
    /// As [`RobustController::step`].
    pub fn step(
        &self,
        state: &mut RobustState<T>,
        t_s: T,
        q: &Configuration<T>,
        nu: &Vector2<T>,
    ) -> Result<RobustOutput<T>, Error> {
        self.step_with(state, t_s, q, nu, None)
    }

    /// One sample on an estimated state (as [`RobustController::step_estimated`]).
    ///
    /// # Errors
    /// As [`RobustController::step_estimated`].
    pub fn step_estimated(
        &self,
        state: &mut RobustState<T>,
        t_s: T,
        q: &Configuration<T>,
        nu: &Vector2<T>,
        disturbance_nm: &Torque<T>,
        hitch_offset_m: T,
    ) -> Result<RobustOutput<T>, Error> {
        let d0 = estimated_offset_m(self.forward.config().params.d1_m, disturbance_nm, hitch_offset_m)?;
        self.step_with(state, t_s, q, nu, Some((disturbance_nm, d0)))
    }

    fn step_with(
        &self,
        state: &mut RobustState<T>,
        t_s: T,
        q: &Configuration<T>,
        nu: &Vector2<T>,
        estimated: Option<(&Torque<T>, T)>,
    ) -> Result<RobustOutput<T>, Error> {
        // The skew's stable inversion looks ahead along the whole segmented reference.
        let reference_at = |t| self.reference(t);
        match self.direction_at(t_s) {
            Some(d) => self.controller(d).step_on::<false, _>(state, t_s, q, nu, estimated, reference_at),
            // The law and the dynamics do not depend on the direction: only the reference does.
            None => self.forward.step_on::<true, _>(state, t_s, q, nu, estimated, reference_at),
        }
    }
}

/// Sampled as [`RobustController`]: ν measured (from u with the nominal model when it is not).
impl<T: Real, F: FlatOutput<T>, const N: usize> SampledControl<T> for RobustStopAndGo<T, F, N> {
    type State = RobustState<T>;

    fn reference(&self, t_s: T) -> Result<Reference<T>, Error> {
        RobustStopAndGo::reference(self, t_s)
    }

    fn reference_pose(&self, t_s: T) -> Result<ReferencePose<T>, Error> {
        RobustStopAndGo::reference_pose(self, t_s)
    }

    fn update(
        &self,
        t_s: T,
        m: &Measurement<T>,
        state: &mut RobustState<T>,
    ) -> Result<ControlOutput<T>, Error> {
        robust_update(
            self.forward.model(),
            m,
            state,
            |state, nu| self.step(state, t_s, &m.q, nu),
            |state, nu, d, d0| self.step_estimated(state, t_s, &m.q, nu, d, d0),
        )
    }

    fn estimates(_state: &RobustState<T>) -> Vector4<T> {
        Vector4::zeros()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

    use super::*;
    use crate::flat::Trajectory;
    use crate::forward_reverse::ForwardReverse;
    use crate::math::all_finite;
    use crate::robust::RobustConfig;
    use crate::robust::supervisor::SupervisorMode;

    fn path() -> ForwardReverse<f64> {
        ForwardReverse {
            x0_m: 0.0,
            y0_m: 0.0,
            heading_rad: 0.0,
            speed_mps: 0.08,
            cruise_s: 10.0,
            brake_s: 5.0,
            dwell_s: 2.0,
            accel_s: 5.0,
            s_length_m: 1.0,
            s_offset_m: 0.4,
            hold_speed_mps: 0.005,
        }
    }

    fn controller(period_s: f64) -> RobustStopAndGo<f64, Trajectory<f64>> {
        let robust =
            RobustController::new(RobustConfig::paper(period_s), Trajectory::ForwardReverse(path())).unwrap();
        RobustStopAndGo::new(robust, path().stop_window()).unwrap()
    }

    /// The configuration of the reference at `t_s`, moved by `offset` (x, y, θ1, θ0).
    fn near_reference(
        c: &RobustStopAndGo<f64, Trajectory<f64>>,
        t_s: f64,
        offset: [f64; 4],
    ) -> Configuration<f64> {
        let r = c.reference(t_s).unwrap();
        Configuration::new(r.xr + offset[0], r.yr + offset[1], r.th1r + offset[2], r.th0r + offset[3])
    }

    #[test]
    fn at_rest_the_law_commands_exactly_zero_and_everything_is_finite() {
        let c = controller(0.033);
        let w = path().stop_window();
        let mut state = c.initial_state();
        // Off the stop's pose by centimetres and degrees, still rolling.
        for (k, (offset, nu)) in [
            ([0.0, 0.0, 0.0, 0.0], Vector2::zeros()),
            ([0.02, -0.015, 0.05, -0.08], Vector2::new(0.004, -0.02)),
            ([-0.01, 0.03, -0.2, 0.3], Vector2::new(-0.003, 0.05)),
        ]
        .into_iter()
        .enumerate()
        {
            let t = w.start_s + 0.1 + 0.033 * k as f64;
            assert_eq!(c.direction_at(t), None);
            let q = near_reference(&c, t, offset);
            let out = c.step(&mut state, t, &q, &nu).unwrap();
            assert!(out.reference.is_standstill());
            assert_eq!(out.kinematic.u_c, Vector2::zeros(), "{k}");
            assert_eq!(out.kinematic.du_c, Vector2::zeros(), "{k}");
            assert_eq!(out.nu_c, Vector2::zeros(), "{k}");
            assert_eq!(out.nu_c_dot, Vector2::zeros(), "{k}");
            let all = [out.tau, out.tau_feedback, out.tau_feedforward, out.tau_compensation];
            assert!(all.iter().all(|t| all_finite(t.iter().copied())));
            assert!(all_finite(out.kinematic.e.iter().copied()) && out.kinematic.v1.is_finite());
            // The loop brakes: the feedback opposes the motion (ε = −ν).
            assert_eq!(out.eps, -nu);
        }
    }

    #[test]
    fn segments_run_in_their_direction_and_the_observer_keeps_its_estimate_through_the_cusp() {
        let h = 0.033;
        let c = controller(h);
        let w = path().stop_window();
        let model = c.controller(Direction::Forward).model();
        // Forward before the window.
        let before = w.start_s - 1.0;
        let q = near_reference(&c, before, [0.0; 4]);
        let out = c.step(&mut c.initial_state(), before, &q, &Vector2::new(0.01, 0.0)).unwrap();
        assert!(out.reference.u1r > 0.0 && out.nu_c[0] > 0.0);
        // Inside the window, a constant torque-level disturbance δ on the Euler model the
        // observer assumes, ν_{k+1} = ν_k + h·G⁻¹(τ − δ − b), the vehicle held at the stop's pose.
        let delta = Torque::new(0.05, -0.03);
        let mut state = c.initial_state();
        let q = near_reference(&c, w.start_s, [0.0; 4]);
        let trig = crate::kinematics::Trig::new(&q);
        let mut nu = Vector2::new(0.003, 0.01);
        let mut t = w.start_s + 1e-3;
        let advance = |state: &mut RobustState<f64>, t: f64, nu: &mut Vector2<f64>| {
            let out = c.step(state, t, &q, nu).unwrap();
            let (gain, bias) = super::super::inertia_adapter::gain_and_bias(model, &trig, nu).unwrap();
            *nu += gain.try_inverse().unwrap() * (out.tau - delta - bias) * h;
            out
        };
        while t < w.end_s - h {
            let out = advance(&mut state, t, &mut nu);
            assert_eq!(out.nu_c, Vector2::zeros());
            t += h;
        }
        // At rest it has learnt δ (a dwell of 2 s is 20 time constants of ω_o = 50 rad/s at 33 ms)
        // and holds the vehicle: no wind-up.
        let learnt = *state.observer().estimate_nm();
        assert!((learnt - delta).norm() < 1e-9, "{learnt:?}");
        assert!(nu.norm() < 1e-9, "{nu:?}");
        // Across the cusp: reverse, the same estimate, the same mode.
        let mode = state.mode();
        let mut t = w.end_s + 1e-3;
        assert_eq!(c.direction_at(t), Some(Direction::Reverse));
        for _ in 0..30 {
            let out = advance(&mut state, t, &mut nu);
            assert!(out.reference.u1r < 0.0, "the reverse segment's reference backs");
            assert!((state.observer().estimate_nm() - delta).norm() < 1e-9);
            assert_eq!(
                out.tau_compensation,
                *state.observer().estimate_nm() + *state.observer().rate_nmps() * h
            );
            t += h;
        }
        assert_eq!(state.mode(), mode);
        assert_eq!(mode, SupervisorMode::Tracking);
        let q = near_reference(&c, w.end_s + 3.0, [0.0; 4]);
        let out = c.step(&mut state, w.end_s + 3.0, &q, &Vector2::new(-0.02, 0.0)).unwrap();
        assert!(out.nu_c[0] < 0.0, "the reverse segment's command backs: {:?}", out.nu_c);
    }
}
