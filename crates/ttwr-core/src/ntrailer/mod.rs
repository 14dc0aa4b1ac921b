//! A tractor towing N on-axle trailers (N = 1…5): kinematics, Lagrangian dynamics reduced by the
//! natural orthogonal complement, the flatness map with the last trailer's axle midpoint as flat
//! output, and a cascade tracking law with computed torque (derivation: `docs/ntrailer.md`).
//!
//! Conventions. Bodies are numbered from the front: body 0 is the tractor, body i (1 ≤ i ≤ N)
//! the i-th trailer, hitched on the axle midpoint P_{i−1} of the body ahead. The configuration
//! q = (x, y, θ_N, …, θ_1, θ_0) has D = N + 3 entries, (x, y) the last trailer's axle midpoint
//! P_N: for N = 1 it is the single-trailer q = (x, y, θ1, θ0) of [`crate::Configuration`].
//! Body i's heading sits at index [`theta_index`]`(N, i)` = 2 + N − i. The hitch angle of
//! trailer i is ψ_i = θ_{i−1} − θ_i. ν = (v0, ω0) are the tractor's velocities, as in
//! [`crate::kinematics`].
//!
//! Both N and D are const generics (stable Rust cannot write N + 3 in a type); every type checks
//! D = N + 3 when it is built, at compile time. Use the aliases of [`chain`] or write
//! `NTrailerModel<f64, 2, 5>` for two trailers.

pub mod chain;
pub mod dynamics;
pub mod flat;
pub mod jet;
pub mod kinematics;
pub mod law;
pub mod lq_error;
pub mod lq_law;
pub mod model;
pub mod s_curve_jet;
pub mod segments;
pub mod simulate;
pub mod source;
pub mod timed_path;

pub use chain::{Chain1, Chain2, Chain3, Chain4, Chain5};
pub use model::{NTrailerModel, NTrailerParams, TractorBody, TrailerBody};

/// The most trailers a chain may have.
pub const MAX_TRAILERS: usize = 5;

/// The configuration of a chain with D = N + 3 coordinates.
pub type ChainConfiguration<T, const D: usize> = nalgebra::SVector<T, D>;

/// The index of body `body`'s heading in q (body 0 the tractor, N the last trailer).
#[inline]
pub const fn theta_index(trailers: usize, body: usize) -> usize {
    2 + trailers - body
}
