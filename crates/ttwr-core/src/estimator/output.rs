//! What the estimator takes and gives: a camera pose, the outcome of fusing it, the status, the
//! estimate and the counts of what it did.

use nalgebra::{SVector, Vector2};

use crate::{Configuration, Torque};

use super::filter::{Covariance, STATES};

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
    /// No pose fused for longer than [`EstimatorConfig::blind_after_s`](super::EstimatorConfig::blind_after_s): prediction only.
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
    /// [`EstimatorConfig::hitch_offset_trusted_std_m`](super::EstimatorConfig::hitch_offset_trusted_std_m), the model's d0 before \[m\].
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
