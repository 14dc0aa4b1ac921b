//! The controller's view through the sensor models: the camera's poses and the encoders'
//! counts go into the core's [`Estimator`]; the controller gets its estimate (q̂, ν̂, δ̂) at
//! every sample, and the estimator the torque commanded.

use crate::plant::PlantState;
use ttwr_core::Torque;
use ttwr_core::closed_loop::{Measurement, Sensed, Sensing, SensingFailure};
use ttwr_core::estimator::{CameraPose, Estimator, EstimatorConfig, EstimatorCounts, EstimatorStatus};
use ttwr_core::kinematics::{Trig, u_from_nu_matrix};
use ttwr_core::model::Model;

use super::camera::CameraModel;
use super::encoders::EncoderModel;
use crate::scenario::sensors::SensorsSpec;

/// Events the estimator keeps (torques and encoder readings since the last fused frame: one
/// torque per control instant, one more event per instant with encoders): with a controller at
/// every 1 ms plant step it absorbs a latency plus frame period of about 2 s (1 s with
/// encoders), at 33 ms about 67 s; [`check_reachable`] refuses a scenario beyond it.
pub const HISTORY: usize = 2048;

/// The least camera noise the estimator assumes [m, rad]: a noise-free camera still quantises
/// (the vision pipeline on clean frames: 0.02 mm, 0.2 mrad, docs/estimator.md, §7).
const NOISE_FLOOR: (f64, f64) = (2e-5, 2e-4);

/// The estimator's configuration for a scenario's sensors and the controller's nominal model:
/// the recommended settings with the camera's noise (at least the floor of 0.02 mm and 0.2 mrad) and encoders.
pub fn estimator_config(spec: &SensorsSpec, nominal: &Model<f64>) -> EstimatorConfig<f64> {
    let c = &spec.camera;
    let mut config =
        EstimatorConfig::paper(c.position_noise_m.max(NOISE_FLOOR.0), c.heading_noise_rad.max(NOISE_FLOOR.1));
    config.params = *nominal.params();
    config.encoder_counts_per_rev = spec.encoders.map(|e| e.counts_per_rev);
    if let Some(e) = &spec.estimator {
        config.acceleration_noise = e.acceleration_noise.unwrap_or(config.acceleration_noise);
        config.disturbance_rate_noise_nm =
            e.disturbance_rate_noise_nm.unwrap_or(config.disturbance_rate_noise_nm);
        config.disturbance_step_nm = e.disturbance_step_nm.unwrap_or(config.disturbance_step_nm);
        config.camera_gate_chi2 = e.camera_gate_chi2.unwrap_or(config.camera_gate_chi2);
        config.blind_after_s = e.blind_after_s.unwrap_or(config.blind_after_s);
    }
    config
}

/// Checks that the sensors of `spec` can keep an estimator alive at this control period, before
/// anything runs: a frame (its period, latency and jitter) must arrive before the estimator's
/// blind limit, and the history must hold the events (a torque per control instant, and an
/// encoder reading per instant with encoders) of a latency plus a frame period.
///
/// # Errors
/// [`crate::error::SimError::InvalidScenario`] naming `sensors.camera.latency_s`.
pub fn check_reachable(
    spec: &SensorsSpec,
    nominal: &Model<f64>,
    control_period_s: f64,
) -> Result<(), crate::error::SimError> {
    let c = &spec.camera;
    let oldest_s = c.latency_s + c.latency_jitter_s + 1.0 / c.rate_hz + control_period_s;
    let blind_s = estimator_config(spec, nominal).blind_after_s;
    if oldest_s >= blind_s {
        return Err(crate::error::SimError::invalid(
            "sensors.camera.latency_s",
            &format!(
                "with latency_jitter_s, a frame period and a control period ({oldest_s:.3} s) must stay below \
                 sensors.estimator.blind_after_s ({blind_s} s): every run would go blind"
            ),
        ));
    }
    let per_instant = if spec.encoders.is_some() { 2.0 } else { 1.0 };
    let events = (oldest_s / control_period_s).ceil() * per_instant;
    if events > HISTORY as f64 {
        return Err(crate::error::SimError::invalid(
            "sensors.camera.latency_s",
            &format!(
                "needs {events} events of history at a control period of {control_period_s} s, more than the \
                 estimator's {HISTORY}: shorten the latency or sample the controller less often"
            ),
        ));
    }
    Ok(())
}

/// The sensors of one run and the estimator behind them.
pub struct SensorLoop {
    camera: CameraModel,
    encoders: Option<EncoderModel>,
    estimator: Box<Estimator<f64, HISTORY>>,
    /// The controller's nominal model (u = J(ψ̂)·ν̂).
    nominal: Model<f64>,
    arrived: Vec<CameraPose<f64>>,
}

impl SensorLoop {
    /// The sensors of `spec` (validated) feeding an estimator on the nominal model.
    ///
    /// # Errors
    /// The estimator's configuration errors.
    pub fn new(spec: &SensorsSpec, nominal: &Model<f64>) -> Result<Self, ttwr_core::Error> {
        Ok(Self {
            camera: CameraModel::new(&spec.camera),
            encoders: spec.encoders.as_ref().map(EncoderModel::new),
            estimator: Box::new(Estimator::new(estimator_config(spec, nominal))?),
            nominal: *nominal,
            arrived: Vec::new(),
        })
    }

    /// What the estimator counted.
    pub fn counts(&self) -> EstimatorCounts {
        *self.estimator.counts()
    }

    /// Frames exposed and lost.
    pub fn frames(&self) -> (u64, u64) {
        self.camera.frames()
    }
}

impl Sensing<f64> for SensorLoop {
    fn plant_step(
        &mut self,
        t_s: f64,
        x: &PlantState,
        model: &Model<f64>,
    ) -> Result<(), SensingFailure<f64>> {
        self.camera.observe(t_s, x);
        if let Some(e) = self.encoders.as_mut() {
            e.observe(t_s, x, model);
        }
        Ok(())
    }

    fn measure(&mut self, t_s: f64, _truth: &Measurement<f64>) -> Result<Sensed<f64>, SensingFailure<f64>> {
        let est = &mut self.estimator;
        self.camera.arrived(t_s, &mut self.arrived);
        self.arrived.sort_by(|a, b| a.capture_s.total_cmp(&b.capture_s));
        for pose in &self.arrived {
            est.fuse_camera(pose).map_err(SensingFailure::Estimator)?;
        }
        if let Some(e) = &self.encoders {
            est.read_encoders(t_s, e.counts()).map_err(SensingFailure::Estimator)?;
        }
        let limit = est.config().blind_after_s;
        let Some(estimate) = est.estimate_at(t_s).map_err(SensingFailure::Estimator)? else {
            // No pose at all: waiting is blindness too once it lasts longer than the limit.
            return if t_s > limit { Err(SensingFailure::Blind(t_s, limit)) } else { Ok(Sensed::Waiting) };
        };
        if estimate.status == EstimatorStatus::Blind {
            let since = t_s - est.last_fused_capture_s().unwrap_or(0.0);
            return Err(SensingFailure::Blind(since, limit));
        }
        let u = u_from_nu_matrix(&self.nominal, &Trig::new(&estimate.q)) * estimate.nu;
        let measurement = Measurement {
            q: estimate.q,
            u,
            nu: Some(estimate.nu),
            disturbance_nm: Some(estimate.disturbance_nm),
            hitch_offset_m: Some(estimate.hitch_offset_in_use_m),
        };
        Ok(Sensed::Measured { measurement, estimate: Some(estimate), pose: self.arrived.last().copied() })
    }

    fn commanded(&mut self, t_s: f64, tau: &Torque<f64>) -> Result<(), SensingFailure<f64>> {
        self.estimator.apply_torque(t_s, tau).map_err(SensingFailure::Estimator)
    }
}
