//! How well the estimator did over a run: its errors against the truth and its consistency
//! (NEES), for `summary.json`'s `estimator` entry.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use ttwr_core::closed_loop::EstimateRecord;
use ttwr_core::estimator::EstimatorCounts;
use ttwr_core::math::wrap_angle;

/// The two-sided 95 % bounds of a χ² variable with 6 degrees of freedom (the NEES of q and ν).
pub const NEES_BOUNDS_6: (f64, f64) = (1.237_344, 14.449_375);

/// From this time on the NEES is counted \[s\]: the start's transient (at rest, then the first
/// pose) is not the steady behaviour a consistency test asks about.
pub const NEES_FROM_S: f64 = 1.0;

/// The estimator's record of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EstimatorSummary {
    /// Samples with an estimate.
    pub samples: u64,
    /// RMS of the position error |p̂1 − p1| \[m\].
    pub rms_position_error_m: f64,
    /// RMS of the θ1 error \[rad\].
    pub rms_theta1_error_rad: f64,
    /// RMS of the θ0 error \[rad\].
    pub rms_theta0_error_rad: f64,
    /// RMS of the v0 error [m/s].
    pub rms_v0_error_mps: f64,
    /// RMS of the ω0 error [rad/s].
    pub rms_omega0_error_radps: f64,
    /// Fraction of the samples from 1 s on whose NEES of (q, ν) lies inside its 95 % bounds.
    pub nees_inside_95: f64,
    /// Mean NEES of (q, ν) from 1 s on (6 for a consistent filter).
    pub mean_nees: f64,
    /// Samples from 1 s on whose covariance of (q, ν) was not positive definite (no NEES).
    pub nees_undefined: u64,
    /// Camera frames exposed.
    pub frames_exposed: u64,
    /// Camera frames lost.
    pub frames_dropped: u64,
    /// Poses fused.
    pub poses_fused: u64,
    /// Poses rejected by the gate.
    pub poses_gated: u64,
    /// Poses older than the history.
    pub poses_too_old: u64,
    /// Gated poses fused after all as a disturbance step.
    pub disturbance_steps: u64,
    /// Poses fused without the gate after a lockout.
    pub reacquisitions: u64,
}

/// Accumulates an [`EstimatorSummary`].
#[derive(Debug, Clone, Default)]
pub struct EstimatorMetrics {
    samples: u64,
    sum_sq: [f64; 5],
    nees_samples: u64,
    nees_undefined: u64,
    nees_inside: u64,
    nees_sum: f64,
}

impl EstimatorMetrics {
    /// Adds one sample.
    pub fn add(&mut self, r: &EstimateRecord<'_, f64>) {
        let (e, x) = (r.estimate, r.truth);
        let err = SVector::<f64, 6>::from([
            e.q[0] - x.q[0],
            e.q[1] - x.q[1],
            wrap_angle(e.q[2] - x.q[2]),
            wrap_angle(e.q[3] - x.q[3]),
            e.nu[0] - x.nu[0],
            e.nu[1] - x.nu[1],
        ]);
        self.samples += 1;
        let sq = [
            err[0] * err[0] + err[1] * err[1],
            err[2] * err[2],
            err[3] * err[3],
            err[4] * err[4],
            err[5] * err[5],
        ];
        for (s, v) in self.sum_sq.iter_mut().zip(sq) {
            *s += v;
        }
        if r.t_s >= NEES_FROM_S {
            let p: SMatrix<f64, 6, 6> = e.covariance.fixed_view::<6, 6>(0, 0).into_owned();
            if let Some(chol) = p.cholesky() {
                let nees = err.dot(&chol.solve(&err));
                self.nees_samples += 1;
                self.nees_sum += nees;
                if (NEES_BOUNDS_6.0..=NEES_BOUNDS_6.1).contains(&nees) {
                    self.nees_inside += 1;
                }
            } else {
                // A covariance that is not positive definite has no NEES: counted apart.
                self.nees_undefined += 1;
            }
        }
    }

    /// The summary, with the camera's and the estimator's counts.
    pub fn finish(&self, frames: (u64, u64), counts: &EstimatorCounts) -> EstimatorSummary {
        let n = self.samples.max(1) as f64;
        let rms = |i: usize| (self.sum_sq[i] / n).sqrt();
        let m = self.nees_samples.max(1) as f64;
        EstimatorSummary {
            samples: self.samples,
            rms_position_error_m: rms(0),
            rms_theta1_error_rad: rms(1),
            rms_theta0_error_rad: rms(2),
            rms_v0_error_mps: rms(3),
            rms_omega0_error_radps: rms(4),
            nees_inside_95: self.nees_inside as f64 / m,
            mean_nees: self.nees_sum / m,
            nees_undefined: self.nees_undefined,
            frames_exposed: frames.0,
            frames_dropped: frames.1,
            poses_fused: counts.poses_fused,
            poses_gated: counts.poses_gated,
            poses_too_old: counts.poses_too_old,
            disturbance_steps: counts.disturbance_steps,
            reacquisitions: counts.reacquisitions,
        }
    }
}
