//! The N-trailer vehicle's scenario ([`ChainScenario`]): a tractor towing N copies of the
//! paper's trailer along a path of the last trailer (docs/ntrailer.md). Configuration only; its
//! runs are [`crate::ntrailer`].

use serde::Serialize;
use ttwr_core::ntrailer::MAX_TRAILERS;
use ttwr_core::ntrailer::flat::ChainPath;

use crate::error::SimError;

/// A run of a tractor with `trailers` copies of the paper's trailer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainScenario {
    /// Name (file names and logs).
    pub name: String,
    /// One line on what it shows.
    pub description: String,
    /// N, 1…5.
    pub trailers: usize,
    /// The last trailer's reference P_N(t).
    pub trajectory: ChainPath<f64>,
    /// Duration \[s\].
    pub duration_s: f64,
    /// RK4 step \[s\].
    pub dt_s: f64,
    /// The controller's period in sampled mode \[s\] (a whole multiple of `dt_s`).
    pub sample_period_s: f64,
    /// Per-wheel torque saturation [N·m]; none if absent.
    pub tau_max_nm: Option<f64>,
    /// The start: the reference at t = 0 displaced by (dx \[m\], dy \[m\], dθ0 \[rad\], dθ_N \[rad\]).
    pub initial_offset: [f64; 4],
    /// The plant's masses over the controller's (1 = nominal).
    pub plant_mass_factor: f64,
    /// Period of the 3D-view and chain messages in the MCAP log \[s\].
    pub viz_period_s: f64,
}

impl ChainScenario {
    /// Checks every field.
    ///
    /// # Errors
    /// [`SimError::InvalidScenario`] naming the field.
    pub fn validate(&self) -> Result<(), SimError> {
        if !(1..=MAX_TRAILERS).contains(&self.trailers) {
            return Err(SimError::invalid("trailers", "must be 1 to 5"));
        }
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimError::invalid(field, "must be finite and positive"))
            }
        };
        positive("duration_s", self.duration_s)?;
        positive("dt_s", self.dt_s)?;
        positive("sample_period_s", self.sample_period_s)?;
        positive("plant_mass_factor", self.plant_mass_factor)?;
        positive("viz_period_s", self.viz_period_s)?;
        if let Some(t) = self.tau_max_nm {
            positive("tau_max_nm", t)?;
        }
        let ratio = self.sample_period_s / self.dt_s;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio.max(1.0) {
            return Err(SimError::invalid("sample_period_s", "must be a whole multiple of dt_s"));
        }
        if !self.initial_offset.iter().all(|v| v.is_finite()) {
            return Err(SimError::invalid("initial_offset", "must be finite"));
        }
        self.trajectory.validate().map_err(|e| SimError::invalid("trajectory", &e.to_string()))
    }

    /// The number of RK4 steps of the run.
    pub fn steps(&self) -> u64 {
        (self.duration_s / self.dt_s).round() as u64
    }
}
