//! The layout of the estimator's augmented state: its 13 components, their indices and the
//! vector and covariance types (docs/estimator.md, §2). Public through [`super::filter`]; its own
//! module so that the covariance arithmetic names the layout without importing the filter.

use nalgebra::{SMatrix, SVector};

/// The number of estimated states: q (4), ν (2), δ (2), δ̇ (2), wheel angles φ (2), d0 (1).
pub const STATES: usize = 13;
/// Index of x \[m\] in the state vector.
pub const X: usize = 0;
/// Index of y \[m\].
pub const Y: usize = 1;
/// Index of θ1 \[rad\] (continuous: counts turns, never wrapped).
pub const THETA1: usize = 2;
/// Index of θ0 \[rad\] (continuous).
pub const THETA0: usize = 3;
/// Index of v0 [m/s].
pub const V0: usize = 4;
/// Index of ω0 [rad/s].
pub const OMEGA0: usize = 5;
/// Index of δ_r, the right wheel's lumped disturbance torque [N·m].
pub const DELTA_R: usize = 6;
/// Index of δ_l [N·m].
pub const DELTA_L: usize = 7;
/// Index of δ̇_r [N·m/s].
pub const DELTA_RATE_R: usize = 8;
/// Index of δ̇_l [N·m/s].
pub const DELTA_RATE_L: usize = 9;
/// Index of the right wheel's angle φ_r \[rad\], relative to the last fused encoder count.
pub const PHI_R: usize = 10;
/// Index of φ_l \[rad\].
pub const PHI_L: usize = 11;
/// Index of the hitch offset d0 \[m\] (constant: a random walk of small density).
pub const HITCH_OFFSET: usize = 12;

/// The state vector x = (x, y, θ1, θ0, v0, ω0, δ_r, δ_l, δ̇_r, δ̇_l, φ_r, φ_l, d0).
pub type StateVector<T> = SVector<T, STATES>;
/// Its covariance.
pub type Covariance<T> = SMatrix<T, STATES, STATES>;

/// The states whose columns of A are differences (the others are zero but for δ̇ → δ), in the
/// order [`super::filter::jacobian`] takes them.
pub const DIFFERENTIATED: [usize; 7] = [THETA1, THETA0, V0, OMEGA0, DELTA_R, DELTA_L, HITCH_OFFSET];
