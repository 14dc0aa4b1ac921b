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

mod covariance;
pub mod events;
pub mod filter;
mod state;

use nalgebra::{SVector, Vector2, Vector4};

use crate::error::Error;
use crate::math::{Real, all_finite, lit, wrap_angle};
use crate::model::Model;
use crate::params::VehicleParams;
use crate::{Configuration, Torque};

use events::{EventKind, EventRing};
use filter::{
    Covariance, DELTA_L, DELTA_R, DELTA_RATE_L, DELTA_RATE_R, Filter, HITCH_OFFSET, OMEGA0, PHI_L, PHI_R,
    ProcessNoise, STATES, StateVector, THETA0, THETA1, V0, X, Y,
};

/// Gauss–Newton iterations of the disturbance-step hypothesis of a gated pose.
const STEP_FIT_ITERATIONS: usize = 3;

/// Every setting of the estimator. The defaults ([`EstimatorConfig::paper`]) are argued in
/// docs/estimator.md, §5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig<T> {
    /// The nominal model the filter predicts with (the controller's).
    pub params: VehicleParams<T>,
    /// Standard deviation of a camera position (x, y of P1) \[m\].
    pub camera_position_noise_m: T,
    /// Standard deviation of a camera heading (θ1, θ0) \[rad\].
    pub camera_heading_noise_rad: T,
    /// Encoder counts per wheel revolution, if the wheels have encoders.
    pub encoder_counts_per_rev: Option<u32>,
    /// White acceleration noise on (v0, ω0): unmodelled dynamics [m/s²/√Hz, rad/s²/√Hz].
    pub acceleration_noise: [T; 2],
    /// Random-walk density of each disturbance torque's rate δ̇ [N·m/s/√Hz] (the disturbance is
    /// an integrated random walk).
    pub disturbance_rate_noise_nm: T,
    /// Kinematic noise on (x, y) [m/√s] (wheel slip, the camera's calibration).
    pub position_noise_m: T,
    /// Kinematic noise on (θ1, θ0) [rad/√s].
    pub heading_noise_rad: T,
    /// Random-walk density of the wheel angles [rad/√s] (slip between wheel and floor).
    pub wheel_slip_noise_rad: T,
    /// Standard deviation of the hitch offset d0 before the first frame \[m\] (its prior mean
    /// is the model's d0); 0 keeps d0 at the model's value (not estimated).
    pub hitch_offset_std_m: T,
    /// Random-walk density of d0 [m/√s] (a trailer changed).
    pub hitch_offset_noise_m: T,
    /// d̂0 is offered to the controller ([`Estimate::hitch_offset_in_use_m`]) once its standard
    /// deviation is below this \[m\]: at the start, before the motion has made d0 observable,
    /// the prior's spread would otherwise switch the law to an off-axle hitch on noise.
    pub hitch_offset_trusted_std_m: T,
    /// The longest prediction substep \[s\] (mean and covariance).
    pub max_substep_s: T,
    /// The size of a disturbance step a gated pose is tested against [N·m] (the actuator's
    /// rating: a larger step cannot be compensated anyway).
    pub disturbance_step_nm: T,
    /// The χ² gate of a camera pose (4 degrees of freedom): larger distances are rejected.
    pub camera_gate_chi2: T,
    /// After this many poses in a row rejected by the gate, the filter no longer trusts itself:
    /// it restarts at the next pose, with the velocity and disturbance as uncertain as a
    /// re-acquisition is (a lost track). 0: never.
    pub camera_gate_lockout: u32,
    /// An encoder reading farther than this squared Mahalanobis distance (2 degrees of freedom)
    /// is fused again under the disturbance-step hypothesis (readings are never rejected).
    pub encoder_step_chi2: T,
    /// After this long without a fused camera pose the estimator is blind \[s\].
    pub blind_after_s: T,
    /// Standard deviation of (v0, ω0) at the first frame (the robot starts at rest).
    pub initial_velocity_std: [T; 2],
    /// Standard deviation of each disturbance torque at the first frame [N·m].
    pub initial_disturbance_std_nm: T,
    /// Standard deviation of (v0, ω0) when the filter re-acquires the robot after a lockout.
    pub reacquire_velocity_std: [T; 2],
}

impl<T: Real> EstimatorConfig<T> {
    /// The recommended configuration for the paper's robot seen by a camera with the given
    /// position and heading noise (docs/estimator.md, §5), without encoders.
    pub fn paper(camera_position_noise_m: T, camera_heading_noise_rad: T) -> Self {
        Self {
            params: VehicleParams::paper(),
            camera_position_noise_m,
            camera_heading_noise_rad,
            encoder_counts_per_rev: None,
            acceleration_noise: [lit(0.02), lit(0.2)],
            disturbance_rate_noise_nm: lit(0.05),
            position_noise_m: lit(1e-4),
            heading_noise_rad: lit(1e-4),
            wheel_slip_noise_rad: lit(1e-3),
            hitch_offset_std_m: lit(0.02),
            hitch_offset_noise_m: lit(1e-4),
            hitch_offset_trusted_std_m: lit(1e-3),
            max_substep_s: lit(0.0167),
            disturbance_step_nm: lit(1.0),
            camera_gate_chi2: lit(18.47),
            camera_gate_lockout: 2,
            encoder_step_chi2: lit(13.82),
            blind_after_s: lit(1.0),
            initial_velocity_std: [lit(0.005), lit(0.02)],
            initial_disturbance_std_nm: lit(0.02),
            reacquire_velocity_std: [lit(0.2), lit(2.0)],
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), Error> {
        self.params.validate()?;
        let positive = |v: T| v.is_finite() && v > T::zero();
        let checks = [
            ("camera_position_noise_m", self.camera_position_noise_m),
            ("camera_heading_noise_rad", self.camera_heading_noise_rad),
            ("acceleration_noise[0]", self.acceleration_noise[0]),
            ("acceleration_noise[1]", self.acceleration_noise[1]),
            ("disturbance_rate_noise_nm", self.disturbance_rate_noise_nm),
            ("position_noise_m", self.position_noise_m),
            ("heading_noise_rad", self.heading_noise_rad),
            ("wheel_slip_noise_rad", self.wheel_slip_noise_rad),
            ("max_substep_s", self.max_substep_s),
            ("camera_gate_chi2", self.camera_gate_chi2),
            ("disturbance_step_nm", self.disturbance_step_nm),
            ("encoder_step_chi2", self.encoder_step_chi2),
            ("blind_after_s", self.blind_after_s),
            ("hitch_offset_trusted_std_m", self.hitch_offset_trusted_std_m),
            ("initial_velocity_std[0]", self.initial_velocity_std[0]),
            ("initial_velocity_std[1]", self.initial_velocity_std[1]),
            ("initial_disturbance_std_nm", self.initial_disturbance_std_nm),
            ("reacquire_velocity_std[0]", self.reacquire_velocity_std[0]),
            ("reacquire_velocity_std[1]", self.reacquire_velocity_std[1]),
        ];
        if let Some((name, _)) = checks.iter().find(|(_, v)| !positive(*v)) {
            return Err(Error::InvalidParameter { name });
        }
        let non_negative = |v: T| v.is_finite() && v >= T::zero();
        if !non_negative(self.hitch_offset_std_m) {
            return Err(Error::InvalidParameter { name: "hitch_offset_std_m" });
        }
        if !non_negative(self.hitch_offset_noise_m) {
            return Err(Error::InvalidParameter { name: "hitch_offset_noise_m" });
        }
        if self.encoder_counts_per_rev == Some(0) {
            return Err(Error::InvalidParameter { name: "encoder_counts_per_rev" });
        }
        Ok(())
    }

    /// The angle of one encoder count 2π/counts \[rad\], if there are encoders.
    pub fn encoder_quantum_rad(&self) -> Option<T> {
        self.encoder_counts_per_rev.map(|n| T::two_pi() / lit(f64::from(n)))
    }

    fn process_noise(&self) -> ProcessNoise<T> {
        let sq = |v: T| v * v;
        let mut density = StateVector::zeros();
        density[X] = sq(self.position_noise_m);
        density[Y] = sq(self.position_noise_m);
        density[THETA1] = sq(self.heading_noise_rad);
        density[THETA0] = sq(self.heading_noise_rad);
        density[V0] = sq(self.acceleration_noise[0]);
        density[OMEGA0] = sq(self.acceleration_noise[1]);
        density[DELTA_RATE_R] = sq(self.disturbance_rate_noise_nm);
        density[DELTA_RATE_L] = sq(self.disturbance_rate_noise_nm);
        density[PHI_R] = sq(self.wheel_slip_noise_rad);
        density[PHI_L] = sq(self.wheel_slip_noise_rad);
        density[HITCH_OFFSET] =
            if self.hitch_offset_std_m > T::zero() { sq(self.hitch_offset_noise_m) } else { T::zero() };
        ProcessNoise { density }
    }
}

/// A pose measured by the camera: (x, y, θ1, θ0) of the frame captured at `capture_s` (angles in
/// any range: the filter compares them wrapped).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose<T> {
    /// When the frame was exposed \[s\].
    pub capture_s: T,
    /// The measured configuration.
    pub q: Configuration<T>,
}

/// What became of a camera pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CameraOutcome<T> {
    /// The first pose: the filter starts from it.
    Initialized,
    /// Fused, with its squared Mahalanobis distance.
    Fused(T),
    /// Rejected by the gate, with its squared Mahalanobis distance.
    Gated(T),
    /// Captured before a pose already fused (or before the oldest history kept): ignored.
    TooOld,
}

/// Whether the estimate can be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EstimatorStatus {
    /// No camera pose yet: there is no estimate.
    Waiting,
    /// Poses are being fused.
    Tracking,
    /// No pose fused for longer than [`EstimatorConfig::blind_after_s`]: prediction only.
    Blind,
}

/// The estimate at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate<T> {
    /// Its time \[s\].
    pub t_s: T,
    /// q̂ (angles continuous).
    pub q: Configuration<T>,
    /// ν̂ = (v̂0, ω̂0).
    pub nu: Vector2<T>,
    /// δ̂ = (δ̂_r, δ̂_l), the lumped disturbance torque [N·m] (to be added to the command).
    pub disturbance_nm: Torque<T>,
    /// d̂0, the hitch offset \[m\].
    pub hitch_offset_m: T,
    /// The d0 the controller should use: d̂0 once its standard deviation is below
    /// [`EstimatorConfig::hitch_offset_trusted_std_m`], the model's d0 before \[m\].
    pub hitch_offset_in_use_m: T,
    /// The standard deviation of every state (the square root of the covariance's diagonal).
    pub std: SVector<T, STATES>,
    /// The covariance of (x, y, θ1, θ0, v0, ω0, δ_r, δ_l, δ̇_r, δ̇_l, φ_r, φ_l, d0).
    pub covariance: Covariance<T>,
    /// Whether it can be used.
    pub status: EstimatorStatus,
}

/// What the estimator counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EstimatorCounts {
    /// Camera poses fused (the first one included).
    pub poses_fused: u64,
    /// Camera poses rejected by the gate.
    pub poses_gated: u64,
    /// Gated poses fused after all as a disturbance step.
    pub disturbance_steps: u64,
    /// Camera poses fused without the gate after a lockout (the filter re-acquired the robot).
    pub reacquisitions: u64,
    /// Camera poses ignored because they were older than the history.
    pub poses_too_old: u64,
    /// Events pushed out of a full history (the delayed filter then predicted over them).
    pub history_overflows: u64,
}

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

    /// The filter with a measurement fused under the disturbance-step hypothesis, if a fit
    /// passes `gate` (see [`Estimator::fuse_delayed`]): `reach` predicts a copy of `before` to the
    /// measurement, `measure` fuses it with a gate. The fit is accepted when the measurement's
    /// squared Mahalanobis distance plus the step's own cost Σ(Δδ_i/δ_step)² — the prior of the
    /// hypothesis, which the inflated variance alone does not charge — stays within `gate`. Each
    /// linearisation's step is kept within 1.5·δ_step of `before`'s δ.
    fn fit_disturbance_step(
        &self,
        before: &Filter<T>,
        mut reach: impl FnMut(&mut Filter<T>) -> Result<(), Error>,
        mut measure: impl FnMut(&mut Filter<T>, T) -> Result<(T, bool), Error>,
        gate: T,
    ) -> Result<Option<(Filter<T>, T)>, Error> {
        let bound = self.config.disturbance_step_nm;
        let (step, limit) = (bound * bound, bound * lit(1.5));
        let ungated = T::max_value().unwrap_or(gate);
        let base = Torque::new(before.x[DELTA_R], before.x[DELTA_L]);
        let mut guess = base;
        for _ in 0..STEP_FIT_ITERATIONS {
            let mut f = *before;
            f.x[DELTA_R] = guess[0];
            f.x[DELTA_L] = guess[1];
            f.p[(DELTA_R, DELTA_R)] += step;
            f.p[(DELTA_L, DELTA_L)] += step;
            reach(&mut f)?;
            let mut stepped = f;
            let (d2, fused) = measure(&mut stepped, ungated)?;
            if !fused {
                return Ok(None);
            }
            let change = (Torque::new(stepped.x[DELTA_R], stepped.x[DELTA_L]) - base) / bound;
            let cost = d2 + change.norm_squared();
            if cost <= gate {
                return Ok(Some((stepped, cost)));
            }
            // The fit the gate refused, as the next linearisation's step.
            guess = (Torque::new(stepped.x[DELTA_R], stepped.x[DELTA_L]) - base)
                .map(|v| v.clamp(-limit, limit))
                + base;
            if !all_finite(guess.iter().copied()) {
                return Ok(None);
            }
        }
        Ok(None)
    }

    /// Restarts `f` at the pose after a lockout: q the measured pose (angles continued by the
    /// wrapped difference, so that θ keeps counting turns), δ̇ zero, ν and δ kept with the spreads
    /// of a re-acquisition ([`EstimatorConfig::reacquire_velocity_std`],
    /// [`EstimatorConfig::disturbance_step_nm`]), every correlation with them dropped. Returns
    /// the pose's squared Mahalanobis distance before the restart.
    fn restart_at_pose(&self, f: &mut Filter<T>, pose: &CameraPose<T>) -> T {
        let c = &self.config;
        let y = Vector4::new(
            pose.q[0] - f.x[X],
            pose.q[1] - f.x[Y],
            wrap_angle(pose.q[2] - f.x[THETA1]),
            wrap_angle(pose.q[3] - f.x[THETA0]),
        );
        let (pn, hn) = (c.camera_position_noise_m, c.camera_heading_noise_rad);
        let s: nalgebra::Matrix4<T> = nalgebra::Matrix4::from_fn(|i, j| f.p[(i, j)])
            + nalgebra::Matrix4::from_diagonal(&Vector4::new(pn * pn, pn * pn, hn * hn, hn * hn));
        let d2 = s.cholesky().map_or(T::max_value().unwrap_or(T::zero()), |ch| y.dot(&ch.solve(&y)));
        for (i, v) in [(X, y[0]), (Y, y[1]), (THETA1, y[2]), (THETA0, y[3])] {
            f.x[i] += v;
        }
        // A rate of the disturbance learned before the track was lost would keep ramping δ̂.
        f.x[DELTA_RATE_R] = T::zero();
        f.x[DELTA_RATE_L] = T::zero();
        let spread = [
            (X, pn),
            (Y, pn),
            (THETA1, hn),
            (THETA0, hn),
            (V0, c.reacquire_velocity_std[0]),
            (OMEGA0, c.reacquire_velocity_std[1]),
            (DELTA_R, c.disturbance_step_nm),
            (DELTA_L, c.disturbance_step_nm),
            (DELTA_RATE_R, T::zero()),
            (DELTA_RATE_L, T::zero()),
        ];
        for (i, std) in spread {
            f.p.row_mut(i).fill(T::zero());
            f.p.column_mut(i).fill(T::zero());
            f.p[(i, i)] = std * std;
        }
        d2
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

    /// The encoder reading `seq` at `t_s` fused from `anchor` (the delayed filter, the history
    /// since replayed) under the disturbance-step hypothesis, if a fit passes
    /// [`EstimatorConfig::encoder_step_chi2`].
    fn encoder_step(
        &self,
        anchor: &Filter<T>,
        seq: u64,
        t_s: T,
        counts: [i64; 2],
    ) -> Result<Option<Filter<T>>, Error> {
        let reach = |f: &mut Filter<T>| self.advance_before(f, t_s, seq, false);
        let measure = |f: &mut Filter<T>, gate: T| self.fuse_encoders(f, counts, gate);
        let fit = self.fit_disturbance_step(anchor, reach, measure, self.config.encoder_step_chi2)?;
        Ok(fit.map(|(mut f, _)| {
            f.next_event = seq + 1;
            f
        }))
    }

    /// An encoder reading (the regular path fuses it without a gate: a count is never an outlier,
    /// and a sudden disturbance shows first in the wheels, where a gate would refuse exactly the
    /// readings that reveal it): the true angle of count c lies in [c·Δ, (c + 1)·Δ), so the
    /// measurement is (c + ½)·Δ with the variance Δ²/12 of a uniform quantisation error
    /// (relative to the counts of the previous reading, which keeps the states small).
    fn fuse_encoders(&self, f: &mut Filter<T>, counts: [i64; 2], gate: T) -> Result<(T, bool), Error> {
        let Some(quantum) = self.config.encoder_quantum_rad() else {
            return Ok((T::zero(), true));
        };
        let half = quantum * lit(0.5);
        let variance = quantum * quantum / lit(12.0);
        let Some(base) = f.encoder_base else {
            forget_wheel_angles(f);
            f.x[PHI_R] = half;
            f.x[PHI_L] = half;
            f.p[(PHI_R, PHI_R)] = variance;
            f.p[(PHI_L, PHI_L)] = variance;
            f.encoder_base = Some(counts);
            return Ok((T::zero(), true));
        };
        let moved = [
            lit::<T>((counts[0].wrapping_sub(base[0])) as f64) * quantum,
            lit::<T>((counts[1].wrapping_sub(base[1])) as f64) * quantum,
        ];
        let y = Vector2::new(moved[0] + half - f.x[PHI_R], moved[1] + half - f.x[PHI_L]);
        let (d2, fused) = f.fuse([PHI_R, PHI_L], &y, &Vector2::new(variance, variance), gate)?;
        if fused {
            f.x[PHI_R] -= moved[0];
            f.x[PHI_L] -= moved[1];
            f.encoder_base = Some(counts);
        }
        Ok((d2, fused))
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

/// Resets the wheel-angle states (no encoders, or before the first reading): zero, uncorrelated.
fn forget_wheel_angles<T: Real>(f: &mut Filter<T>) {
    for i in [PHI_R, PHI_L] {
        f.x[i] = T::zero();
        f.p.row_mut(i).fill(T::zero());
        f.p.column_mut(i).fill(T::zero());
    }
}
