//! The scenario's `[sensors]` table: what the controller may measure (docs/estimator.md, §7).
//! Absent, the controller has perfect state feedback, as in the paper's simulations.

use serde::{Deserialize, Serialize};

use crate::error::SimError;

/// The longest camera latency a scenario may ask for \[s\].
pub const MAX_LATENCY_S: f64 = 10.0;

/// The sensors of a scenario: a camera, and optionally wheel encoders.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsSpec {
    /// The overhead camera (required: it is the only absolute measurement).
    pub camera: CameraSpec,
    /// Wheel encoders, if the robot has them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encoders: Option<EncodersSpec>,
    /// The estimator's tuning, where it differs from the recommended one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<EstimatorSpec>,
}

/// The estimator's tuning (docs/estimator.md, §5): each field absent keeps the recommended
/// value of `ttwr_core::estimator::EstimatorConfig::paper`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorSpec {
    /// White acceleration noise on (v0, ω0) [m/s²/√Hz, rad/s²/√Hz].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub acceleration_noise: Option<[f64; 2]>,
    /// Density of the disturbance's rate of change (integrated random walk) [N·m/s/√Hz].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub disturbance_rate_noise_nm: Option<f64>,
    /// The disturbance step a gated pose is tested against [N·m].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub disturbance_step_nm: Option<f64>,
    /// The χ² gate of a camera pose (4 degrees of freedom).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera_gate_chi2: Option<f64>,
    /// Blind after this long without a fused pose \[s\] (the run then fails).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub blind_after_s: Option<f64>,
}

/// An overhead camera that measures the pose (x, y, θ1, θ0) once per frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraSpec {
    /// Frames per second \[Hz\] (default 30, the paper's camera).
    pub rate_hz: f64,
    /// The least time from a frame's exposure to its pose reaching the controller \[s\]
    /// (default 0.033; several frame periods are allowed, up to 10 s).
    pub latency_s: f64,
    /// Each frame's latency is `latency_s` plus a uniform draw in [0, `latency_jitter_s`] \[s\].
    pub latency_jitter_s: f64,
    /// Standard deviation of the measured x and y of P1 \[m\].
    pub position_noise_m: f64,
    /// Standard deviation of the measured θ1 and θ0 \[rad\].
    pub heading_noise_rad: f64,
    /// Probability that a frame yields no pose.
    pub drop_probability: f64,
    /// Seed of the camera's noise, jitter and drops.
    pub seed: u64,
}

impl Default for CameraSpec {
    /// 30 Hz, 33 ms, no jitter, the noise measured on the vision pipeline at 640×480 with the
    /// camera and rendering noise of its camera loop (docs/estimator.md, §7: 0.05 mm per axis,
    /// 0.9 mrad, the tractor's heading, the noisier of the two), no drops, seed 1.
    fn default() -> Self {
        Self {
            rate_hz: 30.0,
            latency_s: 0.033,
            latency_jitter_s: 0.0,
            position_noise_m: 5e-5,
            heading_noise_rad: 9e-4,
            drop_probability: 0.0,
            seed: 1,
        }
    }
}

/// Incremental encoders on both driven wheels, read at every control instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EncodersSpec {
    /// Counts per wheel revolution (default 1024).
    pub counts_per_rev: u32,
}

impl Default for EncodersSpec {
    fn default() -> Self {
        Self { counts_per_rev: 1024 }
    }
}

fn non_negative(name: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(name, "must be finite and non-negative"))
    }
}

impl SensorsSpec {
    /// Checks every field (names as written in the scenario file).
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] naming the field.
    pub fn validate(&self) -> Result<(), SimError> {
        let c = &self.camera;
        if !(c.rate_hz.is_finite() && c.rate_hz > 0.0) {
            return Err(SimError::invalid("sensors.camera.rate_hz", "must be finite and positive"));
        }
        non_negative("sensors.camera.latency_s", c.latency_s)?;
        non_negative("sensors.camera.latency_jitter_s", c.latency_jitter_s)?;
        if c.latency_s + c.latency_jitter_s > MAX_LATENCY_S {
            return Err(SimError::invalid(
                "sensors.camera.latency_s",
                "with latency_jitter_s must be at most 10 s",
            ));
        }
        non_negative("sensors.camera.position_noise_m", c.position_noise_m)?;
        non_negative("sensors.camera.heading_noise_rad", c.heading_noise_rad)?;
        if !(0.0..=1.0).contains(&c.drop_probability) {
            return Err(SimError::invalid("sensors.camera.drop_probability", "must lie in [0, 1]"));
        }
        if let Some(e) = &self.encoders
            && e.counts_per_rev < 1
        {
            return Err(SimError::invalid("sensors.encoders.counts_per_rev", "must be at least 1"));
        }
        if let Some(e) = &self.estimator {
            let positive = |name: &str, v: Option<f64>| match v {
                Some(v) if !(v.is_finite() && v > 0.0) => {
                    Err(SimError::invalid(name, "must be finite and positive"))
                }
                _ => Ok(()),
            };
            positive("sensors.estimator.acceleration_noise[0]", e.acceleration_noise.map(|a| a[0]))?;
            positive("sensors.estimator.acceleration_noise[1]", e.acceleration_noise.map(|a| a[1]))?;
            positive("sensors.estimator.disturbance_rate_noise_nm", e.disturbance_rate_noise_nm)?;
            positive("sensors.estimator.disturbance_step_nm", e.disturbance_step_nm)?;
            positive("sensors.estimator.camera_gate_chi2", e.camera_gate_chi2)?;
            positive("sensors.estimator.blind_after_s", e.blind_after_s)?;
        }
        Ok(())
    }
}
