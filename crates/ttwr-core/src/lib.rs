//! # ttwr-core
//!
//! The model and controllers of a tractor–trailer wheeled robot (TTWR): a differential-drive
//! tractor towing a passive trailer, after *Robust Adaptive Controller for a Tractor–Trailer
//! Mobile Robot* (with the paper's known errata corrected; README, "Deviations").
//!
//! Every module, grouped by what it is:
//!
//! - Foundations: [`error`] (the one error type, [`Error`]), [`math`] (wraps, norms, trig helpers),
//!   [`params`] (vehicle parameters, Table I), validated once into a [`model::Model`] (the
//!   constant groups of (26)), and [`case_studies`] (the initial conditions (69)–(70)).
//! - Model: [`kinematics`] (constraints A(q) (1), S(q) (4), Ṡ, wheel-rate maps (3), off-axle (71)
//!   and the regular tractor-velocity form ν = (v0, ω0)); [`dynamics`] (M, C, B (26), the reduced
//!   model (27)–(31), forward and inverse dynamics).
//! - References: [`flat`] (flat outputs) and [`reference`](mod@reference) (the flatness map
//!   (7)–(10)); the flat outputs beyond the paper: [`spline`] (C⁴ through waypoints),
//!   [`s_curve`] (a lane change) and [`forward_reverse`] (a cusp).
//! - Laws: [`kinematic_law`] (the Lyapunov tracking law (12)–(20) and the exact u̇_c);
//!   [`dynamic_control`] (FLDC (52) and RAFLDC (57)–(58), and the sampled controller of the
//!   firmware); [`robust`] (ours: the paper's kinematic law with a disturbance observer,
//!   yaw-priority torque allocation and a recovery supervisor, docs/robust.md); [`jackknife`]
//!   (a hitch-angle governor for reversing) and [`stop_and_go`] (a reference in segments
//!   joined at stops).
//! - Closing the loop: [`plant`] (the plant the loops integrate, in ν, regular at every hitch
//!   angle), [`integrate`] (the one RK4 step) and [`closed_loop`] (continuous and sampled
//!   loops on any plant and controller, the engine of the simulator and of the firmware).
//! - Estimation: [`estimator`] (the state estimator through an overhead camera and wheel
//!   encoders, docs/estimator.md).
//! - Beyond one trailer: [`ntrailer`] (a tractor with N = 1…5 on-axle trailers: model,
//!   flatness map, cascade law).
//! - Planning (feature `alloc`, on with `std`): [`plan`](mod@plan) (a parking planner for 1–3
//!   trailers in the flat-output space: smooth curvature primitives, hybrid A*, an analytic shot
//!   to the bay, and an independent check of every plan, docs/planner.md).
//!
//! Conventions: q = (x, y, θ1, θ0) with (x, y) the trailer axle midpoint P1, u = (u1, u2) with
//! u1 the speed of P1 and u2 = θ̇0, τ = (τ_right, τ_left). Everything is generic over the float
//! type (`f32`, `f64`) through [`nalgebra::RealField`], uses fixed-size matrices only, never
//! allocates and never panics: inputs outside a law's domain are [`Error`] values.
//!
//! ```
//! use ttwr_core::dynamic_control::{Controller, ControllerConfig, ControllerKind};
//! use ttwr_core::flat::{PaperPath, Trajectory};
//! use ttwr_core::nalgebra::Vector4;
//! use ttwr_core::{Configuration, Velocity};
//!
//! let controller: Controller<f64, _> = Controller::new(
//!     ControllerConfig::paper(ControllerKind::Fldc),
//!     Trajectory::Paper(PaperPath::default()),
//! )?;
//! // The paper's reference starts at (0.42, 0) heading north at 0.02·21·6/50 = 0.0504 m/s.
//! let r = controller.reference(0.0)?;
//! assert!((r.xr - 0.42).abs() < 1e-12 && (r.u1r - 0.0504).abs() < 1e-12);
//! // One update from the initial condition (69), at rest.
//! let q0 = Configuration::new(0.35, -0.58, 0.4 * core::f64::consts::PI, 0.4 * core::f64::consts::PI);
//! let out = controller.update(0.0, &q0, &Velocity::zeros(), &Vector4::zeros())?;
//! assert!(out.tau.iter().all(|t| t.is_finite()) && out.kinematic.v1 > 0.9);
//! // (70) is on the law's singularity and says so.
//! let q70 = Configuration::new(0.35, -0.58, -core::f64::consts::PI, 0.4 * core::f64::consts::PI);
//! let err = controller.update(0.0, &q70, &Velocity::zeros(), &Vector4::zeros()).unwrap_err();
//! assert_eq!(err, ttwr_core::Error::TrailerHeadingErrorLimit);
//! # Ok::<(), ttwr_core::Error>(())
//! ```
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(feature = "alloc")]
extern crate alloc;

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!("ttwr-core needs float maths: enable feature `std` (default) or `libm`");

pub mod case_studies;
pub mod closed_loop;
pub mod dynamic_control;
pub mod dynamics;
pub mod error;
pub mod estimator;
pub mod flat;
mod flatness;
pub mod forward_reverse;
pub mod integrate;
pub mod jackknife;
pub mod kinematic_law;
pub mod kinematics;
pub mod math;
pub mod model;
pub mod ntrailer;
pub mod params;
#[cfg(feature = "alloc")]
pub mod plan;
pub mod plant;
pub mod reference;
pub mod robust;
pub mod s_curve;
pub mod spline;
pub mod stop_and_go;

pub use error::Error;
pub use nalgebra;

/// Configuration vector q = (x, y, θ1, θ0) [m, m, rad, rad].
pub type Configuration<T> = nalgebra::Vector4<T>;
/// Velocity vector u = (u1, u2) = (speed of P1 [m/s], tractor yaw rate θ̇0 [rad/s]), eq. (2).
pub type Velocity<T> = nalgebra::Vector2<T>;
/// Wheel torques τ = (τ_right, τ_left) [N·m].
pub type Torque<T> = nalgebra::Vector2<T>;
