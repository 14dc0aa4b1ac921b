//! The estimator's settings ([`EstimatorConfig`]): the noise of its sensors, the process
//! noise, the gate and the blind limit, with the paper-robot defaults (docs/estimator.md, §5).

use crate::error::Error;
use crate::math::{Real, lit};
use crate::params::VehicleParams;

use super::filter::{
    DELTA_RATE_L, DELTA_RATE_R, HITCH_OFFSET, OMEGA0, PHI_L, PHI_R, ProcessNoise, StateVector, THETA0,
    THETA1, V0, X, Y,
};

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
    /// d̂0 is offered to the controller
    /// ([`Estimate::hitch_offset_in_use_m`](super::Estimate::hitch_offset_in_use_m)) once its
    /// standard deviation is below this \[m\]: at the start, before the motion has made d0
    /// observable, the prior's spread would otherwise switch the law to an off-axle hitch on
    /// noise.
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

    pub(super) fn process_noise(&self) -> ProcessNoise<T> {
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
