//! The encoder model: each wheel's true angle, integrated from the plant's ν at every plant
//! step with the plant's own r and b (trapezoidal rule), read as whole counts (floor).

use crate::plant::PlantState;
use nalgebra::Vector2;
use ttwr_core::kinematics::wheel_rates_from_nu;
use ttwr_core::model::Model;

use crate::scenario::sensors::EncodersSpec;

/// The encoders of one run.
#[derive(Debug, Clone)]
pub struct EncoderModel {
    quantum_rad: f64,
    angle_rad: [f64; 2],
    last: Option<(f64, Vector2<f64>)>,
}

impl EncoderModel {
    /// Encoders of `spec` (validated) on wheels at angle 0.
    pub fn new(spec: &EncodersSpec) -> Self {
        Self {
            quantum_rad: std::f64::consts::TAU / f64::from(spec.counts_per_rev),
            angle_rad: [0.0; 2],
            last: None,
        }
    }

    /// Integrates the wheel angles up to plant time `t_s`, where the state is `x`.
    pub fn observe(&mut self, t_s: f64, x: &PlantState, model: &Model<f64>) {
        let rates = wheel_rates_from_nu(model, &x.nu);
        if let Some((t0, r0)) = self.last {
            let h = t_s - t0;
            for i in 0..2 {
                self.angle_rad[i] += 0.5 * h * (r0[i] + rates[i]);
            }
        }
        self.last = Some((t_s, rates));
    }

    /// The counts (right, left) now.
    pub fn counts(&self) -> [i64; 2] {
        self.angle_rad.map(|a| (a / self.quantum_rad).floor() as i64)
    }
}
