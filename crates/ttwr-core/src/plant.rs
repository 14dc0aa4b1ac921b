//! The plant as the closed loops integrate it: the reduced dynamics in tractor velocities
//! ν = (v0, ω0), regular at every hitch angle (docs/architecture.md; the u-form (27)–(31) is
//! singular at |ψ| = π/2), its state, its rates, the [`Plant`] interface a simulator implements
//! (parameter phases, disturbances, saturation; the case studies' one is [`schedule`]) and the
//! limits beyond which a run has diverged.

pub mod schedule;

use core::fmt;
use core::ops::{Add, Mul};

use nalgebra::Vector2;

use crate::dynamics::ReducedNu;
use crate::error::Error;
use crate::kinematics::{Trig, u_from_nu_matrix};
use crate::math::{Real, lit, mat_mul};
use crate::model::Model;
use crate::{Configuration, Torque, Velocity};

/// The plant's state: configuration q = (x, y, θ1, θ0) and tractor velocities ν = (v0, ω0).
///
/// It is also the type of its own rate (q̇, ν̇) inside an integrator: `Add` and `Mul<T>` act
/// componentwise, so `x + k·h` is the same arithmetic as on the two vectors apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState<T> {
    /// q = (x, y, θ1, θ0) [m, m, rad, rad].
    pub q: Configuration<T>,
    /// ν = (v0, ω0): speed of the tractor axle midpoint P0 along e(θ0) [m/s] and yaw rate [rad/s].
    pub nu: Vector2<T>,
}

impl<T: Real> Add for PlantState<T> {
    type Output = Self;
    fn add(self, rhs: Self) -> Self {
        Self { q: self.q + rhs.q, nu: self.nu + rhs.nu }
    }
}

impl<T: Real> Mul<T> for PlantState<T> {
    type Output = Self;
    fn mul(self, h: T) -> Self {
        Self { q: self.q * h, nu: self.nu * h }
    }
}

/// The plant's rates at one instant and the disturbance it felt there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantRates<T> {
    /// q̇ = S_ν(q)·ν (the ν-form of (4)).
    pub q_dot: Configuration<T>,
    /// ν̇ = M̄1ν⁻¹·(B̄ν·(τ − d) − M̄2ν·ν − C̄ν) (the ν-form of (31)).
    pub nu_dot: Vector2<T>,
    /// The disturbance d as a torque at the wheels [N·m] (zero when none acts).
    pub disturbance_torque: Torque<T>,
}

impl<T: Real> PlantRates<T> {
    /// (q̇, ν̇) as an element of the state space, for an integrator.
    pub fn as_state(&self) -> PlantState<T> {
        PlantState { q: self.q_dot, nu: self.nu_dot }
    }
}

/// The rates of the reduced ν-form dynamics of `model` at `state` (with `trig` =
/// `Trig::new(&state.q)`) for applied wheel torques `tau_applied` and a torque-level
/// disturbance `disturbance_torque` (subtracted from τ, as (57) lumps it).
///
/// # Errors
/// [`Error::Singular`] if M̄1ν is not invertible (only for a non-finite state or parameters).
#[inline(always)]
pub fn rates_nu<T: Real>(
    model: &Model<T>,
    trig: &Trig<T>,
    state: &PlantState<T>,
    tau_applied: &Torque<T>,
    disturbance_torque: &Torque<T>,
) -> Result<PlantRates<T>, Error> {
    let reduced = ReducedNu::from_trig(model, trig, &state.nu);
    let nu_dot = reduced.nu_dot_disturbed(&state.nu, tau_applied, disturbance_torque)?;
    Ok(PlantRates {
        q_dot: mat_mul(&reduced.s_nu, &state.nu),
        nu_dot,
        disturbance_torque: *disturbance_torque,
    })
}

/// What a closed loop needs of a plant. A simulator implements it with its parameter phases,
/// disturbance schedule and actuator saturation; [`NominalPlant`] is the plant equal to one
/// model.
pub trait Plant<T: Real> {
    /// What holds during one integration step (the model in force, which effects are on): a
    /// switch takes effect from the first step that starts at or after its time, so the
    /// right-hand side is smooth inside every step.
    type Context<'a>: Copy
    where
        Self: 'a;

    /// The context of the step starting at `t_s`.
    fn context(&self, t_s: T) -> Self::Context<'_>;

    /// The model in force in `ctx` (what the plant's u = J(ψ)·ν and the logs use).
    fn model<'c>(&self, ctx: &'c Self::Context<'_>) -> &'c Model<T>;

    /// The actuator: the torque applied for a commanded one, and which wheels (right, left)
    /// saturated.
    fn saturate(&self, tau_cmd: &Torque<T>) -> (Torque<T>, [bool; 2]);

    /// The rates at time `t_s` (inside the step of `ctx`) for the applied torque; `trig` is
    /// `Trig::new(&state.q)`, shared with the caller.
    ///
    /// # Errors
    /// The plant's errors (singular mass matrix, a disturbance it cannot express).
    fn rates(
        &self,
        ctx: &Self::Context<'_>,
        t_s: T,
        state: &PlantState<T>,
        trig: &Trig<T>,
        tau_applied: &Torque<T>,
    ) -> Result<PlantRates<T>, Error>;

    /// What a controller measures as u = J(ψ)·ν: the physical speed of P1 and the tractor's
    /// yaw rate (with the plant's own hitch offset).
    fn measured_u(&self, ctx: &Self::Context<'_>, state: &PlantState<T>, trig: &Trig<T>) -> Velocity<T> {
        u_from_nu_matrix(self.model(ctx), trig) * state.nu
    }
}

/// The plant equal to one model: no disturbance, no saturation (the scenario paper-ideal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalPlant<T> {
    /// The plant's model.
    pub model: Model<T>,
}

impl<T: Real> Plant<T> for NominalPlant<T> {
    type Context<'a>
        = &'a Model<T>
    where
        T: 'a;

    fn context(&self, _t_s: T) -> &Model<T> {
        &self.model
    }

    fn model<'c>(&self, ctx: &'c &Model<T>) -> &'c Model<T> {
        ctx
    }

    fn saturate(&self, tau_cmd: &Torque<T>) -> (Torque<T>, [bool; 2]) {
        (*tau_cmd, [false, false])
    }

    fn rates(
        &self,
        ctx: &&Model<T>,
        _t_s: T,
        state: &PlantState<T>,
        trig: &Trig<T>,
        tau_applied: &Torque<T>,
    ) -> Result<PlantRates<T>, Error> {
        rates_nu(ctx, trig, state, tau_applied, &Torque::zeros())
    }
}

/// Beyond these a run is declared diverged (the state is still finite, but no controller
/// recovers from there and the integration would overflow soon after).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DivergenceLimits<T> {
    /// Limit on |v0| [m/s] (default 20).
    pub max_abs_v0_mps: T,
    /// Limit on |ω0| [rad/s] (default 500).
    pub max_abs_omega0_radps: T,
    /// Half-width of the box |x|, |y| the robot must stay in \[m\] (default 100).
    pub max_abs_position_m: T,
}

impl<T: Real> Default for DivergenceLimits<T> {
    fn default() -> Self {
        Self { max_abs_v0_mps: lit(20.0), max_abs_omega0_radps: lit(500.0), max_abs_position_m: lit(100.0) }
    }
}

/// How a state left the [`DivergenceLimits`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Divergence<T> {
    /// A component of q or ν is NaN or infinite.
    NonFinite,
    /// |v0| exceeded its limit: (|v0|, limit) [m/s].
    Speed(T, T),
    /// |ω0| exceeded its limit: (|ω0|, limit) [rad/s].
    YawRate(T, T),
    /// |x| or |y| exceeded the box's half-width \[m\].
    Position(T),
}

impl<T: Real> DivergenceLimits<T> {
    /// The first limit `state` violates, if any (finiteness first, then |v0|, |ω0|, the box).
    #[inline]
    pub fn check(&self, state: &PlantState<T>) -> Option<Divergence<T>> {
        self.check_tractor(&state.q, &state.nu)
    }

    /// The first limit a vehicle's state violates, if any: its configuration `q` (x, y first,
    /// the angles after, as every tractor-trailer configuration here is laid out) and the
    /// tractor's velocities ν = (v0, ω0); finiteness first, then |v0|, |ω0|, the box.
    #[inline]
    pub fn check_tractor<const D: usize>(
        &self,
        q: &nalgebra::SVector<T, D>,
        nu: &Vector2<T>,
    ) -> Option<Divergence<T>> {
        if !q.iter().chain(nu.iter()).all(|v| v.is_finite()) {
            return Some(Divergence::NonFinite);
        }
        let (v0, omega0) = (nu[0].abs(), nu[1].abs());
        if v0 > self.max_abs_v0_mps {
            return Some(Divergence::Speed(v0, self.max_abs_v0_mps));
        }
        if omega0 > self.max_abs_omega0_radps {
            return Some(Divergence::YawRate(omega0, self.max_abs_omega0_radps));
        }
        if q[0].abs().max(q[1].abs()) > self.max_abs_position_m {
            return Some(Divergence::Position(self.max_abs_position_m));
        }
        None
    }
}

impl<T: fmt::Display + fmt::LowerExp> fmt::Display for Divergence<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Divergence::NonFinite => write!(f, "diverged: the plant state is no longer finite"),
            Divergence::Speed(v, limit) => write!(f, "diverged: |v0| = {v:.3e} m/s exceeds {limit} m/s"),
            Divergence::YawRate(w, limit) => {
                write!(f, "diverged: |omega0| = {w:.3e} rad/s exceeds {limit} rad/s")
            }
            Divergence::Position(limit) => write!(f, "diverged: the robot left the {limit} m box"),
        }
    }
}
