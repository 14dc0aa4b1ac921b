//! # ttwr-core
//!
//! The model and controllers of a tractor–trailer wheeled robot (TTWR): a differential-drive
//! tractor towing a passive trailer, after *Robust Adaptive Controller for a Tractor–Trailer
//! Mobile Robot* (the paper in `shared/paper/`, with its ERRATA applied).
//!
//! - [`params`]: vehicle parameters (Table I), validated once into a [`model::Model`].
//! - [`kinematics`]: constraints A(q) (1), S(q) (4), Ṡ, wheel-rate maps (3), off-axle (71) and the
//!   regular tractor-velocity form ν = (v0, ω0).
//! - [`dynamics`]: M, C, B (26), the reduced model (27)–(31), forward and inverse dynamics.
//! - [`flat`] and [`reference`]: flat outputs and the flatness map (7)–(10).
//! - [`kinematic_law`]: the Lyapunov tracking law (12)–(20) and the exact ů_c.
//! - [`dynamic_control`]: FLDC (52) and RAFLDC (57)–(58).
//!
//! Conventions: q = (x, y, θ1, θ0) with (x, y) the trailer axle midpoint P1, u = (u1, u2) with
//! u1 the speed of P1 and u2 = θ̇0, τ = (τ_right, τ_left). Everything is generic over the float
//! type (`f32`, `f64`) through [`nalgebra::RealField`], uses fixed-size matrices only, never
//! allocates and never panics: inputs outside a law's domain are [`Error`] values.
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!("ttwr-core needs float maths: enable feature `std` (default) or `libm`");

pub mod dynamic_control;
pub mod dynamics;
pub mod error;
pub mod flat;
pub mod kinematic_law;
pub mod kinematics;
pub mod math;
pub mod model;
pub mod params;
pub mod reference;

pub use error::Error;
pub use nalgebra;

/// Configuration vector q = (x, y, θ1, θ0) [m, m, rad, rad].
pub type Config<T> = nalgebra::Vector4<T>;
/// Velocity vector u = (u1, u2) = (speed of P1 [m/s], tractor yaw rate θ̇0 [rad/s]), eq. (2).
pub type Velocity<T> = nalgebra::Vector2<T>;
/// Wheel torques τ = (τ_right, τ_left) [N·m].
pub type Torque<T> = nalgebra::Vector2<T>;
