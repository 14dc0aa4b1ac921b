//! The state estimator for a robot seen by an overhead camera alone, optionally with wheel
//! encoders (docs/estimator.md): an extended Kalman filter on the nominal reduced dynamics in
//! tractor velocities ν = (v0, ω0), regular at every hitch angle, driven by the torque the
//! controller applied, with the lumped torque-level disturbance δ (the δ of docs/robust.md, §2)
//! and the two wheel angles as augmented states:
//!
//!   x = (x, y, θ1, θ0, v0, ω0, δ_r, δ_l, δ̇_r, δ̇_l, φ_r, φ_l, d0),
//!   q̇ = S_ν(q)·ν,  M̄1ν·ν̇ + M̄2ν·ν + C̄ν = B̄ν·(τ − δ),  δ̈ = w_δ,  φ̇ = ((v0 ± b·ω0)/r).
//!
//! So the disturbance observer and the state estimator are one filter with one covariance, not
//! two that fight. Camera poses are fused at their **capture** time: the estimator keeps a
//! filter at the last fused frame and every torque and encoder reading since
//! ([`events`]); a frame that arrives late (any latency, several periods included) is fused
//! against the state of its own time and the events carry the correction to the present.
//! A pose whose Mahalanobis distance exceeds a χ² gate is rejected, not fused; without frames the
//! estimator predicts, its covariance grows, and after [`EstimatorConfig::blind_after_s`] it
//! reports [`EstimatorStatus::Blind`].
//!
//! `no_std`, f32 and f64, no allocation: the history is a ring of `N` events (const generic).

mod config;
mod covariance;
mod encoders;
pub mod events;
pub mod filter;
mod output;
mod state;
mod step_fit;

pub use config::EstimatorConfig;
use encoders::forget_wheel_angles;
pub use output::{CameraOutcome, CameraPose, Estimate, EstimatorCounts, EstimatorStatus};

use nalgebra::{Vector2, Vector4};

use crate::error::Error;
use crate::math::{Real, all_finite, lit, wrap_angle};
use crate::model::Model;
use crate::{Configuration, Torque};

use events::{EventKind, EventRing};
use filter::{
    Covariance, DELTA_L, DELTA_R, Filter, HITCH_OFFSET, OMEGA0, ProcessNoise, StateVector, THETA0, THETA1,
    V0, X, Y,
};

/// Gauss–Newton iterations of the disturbance-step hypothesis of a gated pose.
const STEP_FIT_ITERATIONS: usize = 3;

/// The estimator with a history of at most `N` events (torques and encoder readings since the
/// last fused frame; `N` bounds the latency it can absorb: at least the latency plus a frame
/// period, divided by the control period).
#[derive(Debug, Clone)]
pub struct Estimator<T, const N: usize> {
    config: EstimatorConfig<T>,
    model: Model<T>,
    noise: ProcessNoise<T>,
    /// The filter at the last fused camera frame.
    delayed: Option<Filter<T>>,
    /// The filter at the present.
    present: Option<Filter<T>>,
    events: EventRing<T, N>,
    /// The torque in force before the oldest event held (while there is no filter yet).
    tau_before_events: Torque<T>,
    now_s: T,
    /// The time of the newest event pushed (the ring may have dropped it already).
    last_event_s: Option<T>,
    last_fused_capture_s: Option<T>,
    /// Poses rejected by the gate since the last fused one.
    gated_in_a_row: u32,
    counts: EstimatorCounts,
}

impl<T: Real, const N: usize> Estimator<T, N> {
    /// Validates `config` and builds an estimator with no estimate yet.
    ///
    /// # Errors
    /// As [`EstimatorConfig::validate`]; [`Error::InvalidParameter`] `history` if `N` < 2.
    pub fn new(config: EstimatorConfig<T>) -> Result<Self, Error> {
        config.validate()?;
        if N < 2 {
            return Err(Error::InvalidParameter { name: "history" });
        }
        Ok(Self {
            model: Model::new(config.params)?,
            noise: config.process_noise(),
            config,
            delayed: None,
            present: None,
            events: EventRing::new(),
            tau_before_events: Torque::zeros(),
            now_s: T::zero(),
            last_event_s: None,
            last_fused_capture_s: None,
            gated_in_a_row: 0,
            counts: EstimatorCounts::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &EstimatorConfig<T> {
        &self.config
    }

    /// The exposure time of the last camera pose fused, if any.
    pub fn last_fused_capture_s(&self) -> Option<T> {
        self.last_fused_capture_s
    }

    /// What it counted so far.
    pub fn counts(&self) -> &EstimatorCounts {
        &self.counts
    }

    /// The present covariance of (x, y, θ1, θ0, v0, ω0, δ_r, δ_l, δ̇_r, δ̇_l, φ_r, φ_l, d0), once there is an
    /// estimate.
    pub fn covariance(&self) -> Option<&Covariance<T>> {
        self.present.as_ref().map(|f| &f.p)
    }

    /// Records the torque applied from `t_s` on (what the controller commanded, after its own
    /// allocation).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite input, [`Error::OutOfOrder`] if `t_s` is before the
    /// last event; the model's errors while the history makes room.
    pub fn apply_torque(&mut self, t_s: T, tau: &Torque<T>) -> Result<(), Error> {
        if !(t_s.is_finite() && all_finite(tau.iter().copied())) {
            return Err(Error::NonFinite { what: "applied torque" });
        }
        self.push(t_s, EventKind::Torque(*tau))
    }

    /// Records the encoder counts (right, left) read at `t_s` (fused when the estimate reaches
    /// `t_s`, and again whenever a late camera frame is fused before it). Ignored without
    /// encoders in the configuration.
    ///
    /// # Errors
    /// As [`Estimator::apply_torque`].
    pub fn read_encoders(&mut self, t_s: T, counts: [i64; 2]) -> Result<(), Error> {
        if self.config.encoder_counts_per_rev.is_none() {
            return Ok(());
        }
        if !t_s.is_finite() {
            return Err(Error::NonFinite { what: "encoder time" });
        }
        self.push(t_s, EventKind::Encoders(counts))
    }

    /// Fuses a camera pose at its capture time and carries the correction to the present.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite pose; the model's errors.
    pub fn fuse_camera(&mut self, pose: &CameraPose<T>) -> Result<CameraOutcome<T>, Error> {
        if !(pose.capture_s.is_finite() && all_finite(pose.q.iter().copied())) {
            return Err(Error::NonFinite { what: "camera pose" });
        }
        let outcome = match self.delayed.take() {
            None => {
                self.delayed = Some(self.first_filter(pose));
                self.counts.poses_fused += 1;
                self.last_fused_capture_s = Some(pose.capture_s);
                CameraOutcome::Initialized
            }
            Some(f) if pose.capture_s < f.t_s => {
                self.delayed = Some(f);
                self.counts.poses_too_old += 1;
                return Ok(CameraOutcome::TooOld);
            }
            Some(f) => {
                let lockout = self.config.camera_gate_lockout;
                let reacquire = lockout > 0 && self.gated_in_a_row >= lockout;
                let result = self.fuse_delayed(f, pose, reacquire);
                let (after, d2, fused, stepped) = match result {
                    Ok(r) => r,
                    Err(e) => {
                        self.delayed = Some(f);
                        return Err(e);
                    }
                };
                // A gated pose leaves the delayed filter at the last fused frame: the next pose's
                // step hypothesis then starts where the evidence for a step began.
                self.delayed = Some(if fused { after } else { f });
                if fused {
                    self.counts.poses_fused += 1;
                    self.counts.disturbance_steps += u64::from(stepped);
                    self.counts.reacquisitions += u64::from(reacquire);
                    self.gated_in_a_row = 0;
                    self.last_fused_capture_s = Some(pose.capture_s);
                    CameraOutcome::Fused(d2)
                } else {
                    self.counts.poses_gated += 1;
                    self.gated_in_a_row += 1;
                    CameraOutcome::Gated(d2)
                }
            }
        };
        if let Some(f) = &self.delayed {
            self.events.drop_before(f.next_event);
        }
        // The present again from the corrected past.
        let mut present = self.delayed;
        let target = if self.now_s > pose.capture_s { self.now_s } else { pose.capture_s };
        if let Some(p) = present.as_mut() {
            self.advance(p, target)?;
        }
        self.present = present;
        self.now_s = target;
        Ok(outcome)
    }

    /// The estimate at `t_s` (not before the last one asked for), `None` before the first
    /// camera pose.
    ///
    /// # Errors
    /// [`Error::OutOfOrder`] if `t_s` is before the last estimate; the model's errors.
    pub fn estimate_at(&mut self, t_s: T) -> Result<Option<Estimate<T>>, Error> {
        if !t_s.is_finite() {
            return Err(Error::NonFinite { what: "estimate time" });
        }
        if t_s < self.now_s {
            return Err(Error::OutOfOrder { what: "estimate time" });
        }
        self.now_s = t_s;
        let Some(mut present) = self.present.take() else {
            return Ok(None);
        };
        let result = self.advance(&mut present, t_s);
        self.present = Some(present);
        result?;
        let status = match self.last_fused_capture_s {
            Some(t) if t_s - t > self.config.blind_after_s => EstimatorStatus::Blind,
            _ => EstimatorStatus::Tracking,
        };
        let x = &present.x;
        Ok(Some(Estimate {
            t_s,
            q: Configuration::new(x[X], x[Y], x[THETA1], x[THETA0]),
            nu: Vector2::new(x[V0], x[OMEGA0]),
            disturbance_nm: Torque::new(x[DELTA_R], x[DELTA_L]),
            hitch_offset_m: x[HITCH_OFFSET],
            hitch_offset_in_use_m: if present.p[(HITCH_OFFSET, HITCH_OFFSET)]
                <= self.config.hitch_offset_trusted_std_m * self.config.hitch_offset_trusted_std_m
            {
                x[HITCH_OFFSET]
            } else {
                self.config.params.d0_m
            },
            std: present.p.diagonal().map(|v| v.max(T::zero()).sqrt()),
            covariance: present.p,
            status,
        }))
    }

    /// The filter of the first pose: q measured, at rest, δ = 0; the torque in force is the
    /// last one applied up to its capture time, and the events up to then are consumed.
    fn first_filter(&mut self, pose: &CameraPose<T>) -> Filter<T> {
        let c = &self.config;
        let mut tau = self.tau_before_events;
        while let Some(e) = self.events.get(0).copied() {
            if e.t_s > pose.capture_s {
                break;
            }
            if let EventKind::Torque(t) = e.kind {
                tau = t;
            }
            self.events.pop();
        }
        self.tau_before_events = tau;
        let mut x = StateVector::zeros();
        x.fixed_rows_mut::<4>(X).copy_from(&pose.q);
        let sq = |v: T| v * v;
        let mut variance = StateVector::zeros();
        variance[X] = sq(c.camera_position_noise_m);
        variance[Y] = sq(c.camera_position_noise_m);
        variance[THETA1] = sq(c.camera_heading_noise_rad);
        variance[THETA0] = sq(c.camera_heading_noise_rad);
        variance[V0] = sq(c.initial_velocity_std[0]);
        variance[OMEGA0] = sq(c.initial_velocity_std[1]);
        x[HITCH_OFFSET] = c.params.d0_m;
        variance[HITCH_OFFSET] = sq(c.hitch_offset_std_m);
        variance[DELTA_R] = sq(c.initial_disturbance_std_nm);
        variance[DELTA_L] = sq(c.initial_disturbance_std_nm);
        Filter {
            t_s: pose.capture_s,
            x,
            p: Covariance::from_diagonal(&variance),
            tau,
            next_event: self.events.get(0).map_or(self.events.next_seq(), |e| e.seq),
            encoder_base: None,
        }
    }

    /// The delayed filter `f` advanced to the pose's capture time with the pose fused, or
    /// gated. A pose the gate rejects is tried once more against the hypothesis that the
    /// disturbance stepped since the last fused pose (its variance raised by
    /// [`EstimatorConfig::disturbance_step_nm`]² there, so that the prediction correlates the
    /// step with the pose): a sudden torque disturbance is then estimated within one frame
    /// instead of being gated as an outlier, while a pose that no disturbance within the bound
    /// explains stays rejected. After a lockout the pose is fused without the gate.
    fn fuse_delayed(
        &self,
        before: Filter<T>,
        pose: &CameraPose<T>,
        reacquire: bool,
    ) -> Result<(Filter<T>, T, bool, bool), Error> {
        let mut f = before;
        self.advance(&mut f, pose.capture_s)?;
        if reacquire {
            // The filter lost the robot: start again from the pose (as from the first one),
            // the velocity and disturbance kept but as uncertain as a re-acquisition is.
            let d2 = self.restart_at_pose(&mut f, pose);
            return Ok((f, d2, true, false));
        }
        let (d2, fused) = self.fuse_pose(&mut f, pose, self.config.camera_gate_chi2)?;
        if fused {
            return Ok((f, d2, fused, false));
        }
        // The step's effect on the pose is far from linear (a 1 N·m yaw torque turns the tractor
        // by tenths of a radian in one frame), so the hypothesis is fitted by Gauss–Newton: the
        // prediction is linearised again about the step the last fit found, the step's prior
        // spread kept, until the fit passes the gate or the iterations run out.
        // A fit that fails numerically (a step far beyond the bound spins the model) leaves the
        // pose gated.
        let reach = |f: &mut Filter<T>| self.advance(f, pose.capture_s);
        let measure = |f: &mut Filter<T>, gate: T| self.fuse_pose(f, pose, gate);
        Ok(match self.fit_disturbance_step(&before, reach, measure, self.config.camera_gate_chi2) {
            Ok(Some((stepped, d2_stepped))) => (stepped, d2_stepped, true, true),
            Ok(None) | Err(_) => (f, d2, false, false),
        })
    }

    /// The camera residual (x, y, wrapped θ1, wrapped θ0) fused into `f` unless its squared
    /// Mahalanobis distance exceeds `gate`.
    fn fuse_pose(&self, f: &mut Filter<T>, pose: &CameraPose<T>, gate: T) -> Result<(T, bool), Error> {
        let x = &f.x;
        let y = Vector4::new(
            pose.q[0] - x[X],
            pose.q[1] - x[Y],
            wrap_angle(pose.q[2] - x[THETA1]),
            wrap_angle(pose.q[3] - x[THETA0]),
        );
        let (p, h) = (self.config.camera_position_noise_m, self.config.camera_heading_noise_rad);
        let variance = Vector4::new(p * p, p * p, h * h, h * h);
        let result = f.fuse([X, Y, THETA1, THETA0], &y, &variance, gate)?;
        f.bound_hitch_offset(self.config.params.d1_m * lit(0.5));
        Ok(result)
    }

    /// Predicts `f` to `target_s` through every event it has not processed up to then.
    fn advance(&self, f: &mut Filter<T>, target_s: T) -> Result<(), Error> {
        self.advance_before(f, target_s, u64::MAX, true)
    }

    /// [`Estimator::advance`] through the events before sequence number `stop_seq` only. An
    /// encoder reading whose squared Mahalanobis distance exceeds
    /// [`EstimatorConfig::encoder_step_chi2`] is, when `step_tests` and the delayed filter is
    /// there to start from, fused again under the hypothesis that the disturbance stepped since
    /// the last fused frame (the delayed filter, every reading since replayed): the wheels show
    /// a sudden torque within milliseconds, long before the camera does, but one reading alone
    /// cannot tell a torque from a velocity.
    fn advance_before(
        &self,
        f: &mut Filter<T>,
        target_s: T,
        stop_seq: u64,
        step_tests: bool,
    ) -> Result<(), Error> {
        let mut i = 0;
        while let Some(e) = self.events.get(i).copied() {
            i += 1;
            if e.seq < f.next_event {
                continue;
            }
            if e.t_s > target_s || e.seq >= stop_seq {
                break;
            }
            f.predict(&self.model, &self.noise, e.t_s - f.t_s, self.config.max_substep_s)?;
            match e.kind {
                EventKind::Torque(tau) => f.tau = tau,
                EventKind::Encoders(counts) => {
                    let (d2, _) = self.fuse_encoders(f, counts, T::max_value().unwrap_or(T::one()))?;
                    if step_tests
                        && d2 > self.config.encoder_step_chi2
                        && let Some(anchor) = self.delayed.as_ref().filter(|a| a.t_s < e.t_s)
                        && let Ok(Some(stepped)) = self.encoder_step(anchor, e.seq, e.t_s, counts)
                    {
                        *f = stepped;
                    }
                }
            }
            f.next_event = e.seq + 1;
        }
        f.predict(&self.model, &self.noise, target_s - f.t_s, self.config.max_substep_s)?;
        if self.config.encoder_counts_per_rev.is_none() {
            forget_wheel_angles(f);
        }
        Ok(())
    }

    /// Appends an event, making room first by predicting the delayed filter over the oldest.
    fn push(&mut self, t_s: T, kind: EventKind<T>) -> Result<(), Error> {
        if self.last_event_s.is_some_and(|last| t_s < last) || t_s < self.now_s {
            return Err(Error::OutOfOrder { what: "estimator event time" });
        }
        self.last_event_s = Some(t_s);
        if self.events.is_full() {
            let oldest = self.events.get(0).copied();
            match (self.delayed.take(), oldest) {
                (Some(mut f), Some(e)) => {
                    let result = self.advance(&mut f, e.t_s);
                    self.delayed = Some(f);
                    result?;
                    self.counts.history_overflows += 1;
                    self.events.drop_before(f.next_event);
                }
                (None, Some(e)) => {
                    if let EventKind::Torque(tau) = e.kind {
                        self.tau_before_events = tau;
                    }
                }
                _ => {}
            }
            if self.events.is_full() {
                self.events.pop();
            }
        }
        self.events.push(t_s, kind);
        Ok(())
    }
}
