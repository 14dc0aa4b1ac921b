//! An LQ tracking law on the whole chain, for both directions of motion and in particular for
//! reversing, where the cascade of [`super::law`] does not hold (derivation: `docs/ntrailer.md`,
//! "Reversing: an LQ law on the whole chain").
//!
//! Backing up, each trailer's hitch angle is open-loop unstable: the tractor must steer the
//! whole chain, feeding back every hitch. The law linearises the error z of [`super::lq_error`]
//! about the reference in arc length, dz/ds = σ·Â·z + B̂·δν/|v0r|, designs the LQ gain K of
//! that linear system at every reference instant (the algebraic Riccati equation of
//! [`crate::math::care`]: a gain scheduled on the reference, constant on a circle), and commands
//!
//! ```text
//! ν_c = ν_r − |v0r|·K·z,      ν̇_c = ν̇_r − σ·v̇0r·K·z − |v0r|·K·ż
//! ```
//!
//! (K̇·z is left out: the schedule moves with the reference's curvature and is constant on a
//! circle), realised by the computed torque of the cascade. Scaling the feedback by |v0r| makes
//! the closed loop the same per metre at every speed, and zero at rest, where the chain cannot be
//! steered (at a cusp). A hitch governor scales ν_c down as the largest |ψ_i| nears its limit.

use nalgebra::{SMatrix, SVector, Vector2};

use super::flat::ChainReference;
use super::kinematics::ChainTrig;
use super::law::{ChainControlOutput, check_state, computed_torque, lateral_error, tractor_error};
use super::lq_error::{chain_error, chain_error_rate, error_linearisation};
use super::model::{NTrailerModel, NTrailerParams};
use super::source::{ChainLaw, ChainReferenceSource};
use crate::error::Error;
use crate::math::care::solve_care;
use crate::math::{Real, lit};
use crate::reference::Direction;
use crate::s_curve::smoothstep9;

/// The LQ weights by Bryson's rule: the size of each error (or command) that costs as much as
/// any other. Q = Tᵀ·diag(1/size²)·T on (e_s, e_d, δθ_N, δψ_N, …, δψ_1), R on the commands per
/// metre of travel (δv0/|v0r|, δω0/|v0r|).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqWeights<T> {
    /// Along-track error of the last axle \[m\].
    pub along_m: T,
    /// Cross-track error of the last axle \[m\].
    pub lateral_m: T,
    /// Heading error of the last trailer \[rad\].
    pub heading_rad: T,
    /// Error of every hitch angle \[rad\].
    pub hitch_rad: T,
    /// Speed command δv0/|v0r| (dimensionless).
    pub speed_ratio: T,
    /// Yaw-rate command per metre δω0/|v0r| [rad/m].
    pub turn_per_m: T,
}

impl<T: Real> Default for LqWeights<T> {
    fn default() -> Self {
        Self {
            along_m: lit(0.01),
            lateral_m: lit(0.01),
            heading_rad: lit(0.05),
            hitch_rad: lit(0.1),
            speed_ratio: lit(0.5),
            turn_per_m: lit(5.0),
        }
    }
}

/// The hitch governor: above `activation_rad` of the largest |ψ_i| the command is scaled by
/// 1 − λ, λ a degree-9 smoothstep reaching 1 at `limit_rad`, where the chain stops (every rate
/// but the tractor's yaw is proportional to v0, and the yaw command is scaled too).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HitchGovernor<T> {
    /// Below this largest |ψ_i| the command is untouched \[rad\].
    pub activation_rad: T,
    /// At this largest |ψ_i| the command is zero \[rad\].
    pub limit_rad: T,
}

impl<T: Real> Default for HitchGovernor<T> {
    fn default() -> Self {
        Self { activation_rad: lit(1.0), limit_rad: lit(1.3) }
    }
}

/// Everything that configures the LQ chain law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainLqConfig<T, const N: usize> {
    /// The controller's (nominal) chain.
    pub params: NTrailerParams<T, N>,
    /// The LQ weights.
    pub weights: LqWeights<T>,
    /// K = diag(k_v0, k_ω0) of the computed torque [1/s], default (20, 20) as Table II.
    pub k_dynamic: [T; 2],
    /// Largest |ψ_i| the controller accepts before it reports a jackknife \[rad\] (default 1.5).
    pub max_abs_hitch_rad: T,
    /// The hitch governor, `None` for none.
    pub governor: Option<HitchGovernor<T>>,
    /// The most doubling steps of the Riccati solver (default 40; about ten are needed).
    pub riccati_max_steps: usize,
}

impl<T: Real, const N: usize> ChainLqConfig<T, N> {
    /// The paper's vehicle with N copies of its trailer, the default weights and governor.
    pub fn paper_chain() -> Self {
        Self {
            params: NTrailerParams::paper_chain(),
            weights: LqWeights::default(),
            k_dynamic: [lit(20.0), lit(20.0)],
            max_abs_hitch_rad: lit(1.5),
            governor: Some(HitchGovernor::default()),
            riccati_max_steps: 40,
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), Error> {
        self.params.validate()?;
        let positive = |v: T| v.is_finite() && v > T::zero();
        let w = &self.weights;
        for (name, v) in [
            ("weights.along_m", w.along_m),
            ("weights.lateral_m", w.lateral_m),
            ("weights.heading_rad", w.heading_rad),
            ("weights.hitch_rad", w.hitch_rad),
            ("weights.speed_ratio", w.speed_ratio),
            ("weights.turn_per_m", w.turn_per_m),
            ("k_dynamic[0]", self.k_dynamic[0]),
            ("k_dynamic[1]", self.k_dynamic[1]),
        ] {
            if !positive(v) {
                return Err(Error::InvalidParameter { name });
            }
        }
        if !(positive(self.max_abs_hitch_rad) && self.max_abs_hitch_rad < T::frac_pi_2()) {
            return Err(Error::InvalidParameter { name: "max_abs_hitch_rad" });
        }
        if let Some(g) = self.governor
            && !(positive(g.activation_rad)
                && g.activation_rad < g.limit_rad
                && g.limit_rad <= self.max_abs_hitch_rad)
        {
            return Err(Error::InvalidParameter { name: "governor" });
        }
        if self.riccati_max_steps == 0 {
            return Err(Error::InvalidParameter { name: "riccati_max_steps" });
        }
        Ok(())
    }
}

/// The LQ design at one reference instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqReference<T, const D: usize> {
    /// The chain's reference.
    pub chain: ChainReference<T, D>,
    /// σ = +1 forward, −1 reversing (defined at rest too).
    pub sign: T,
    /// The gain K (per metre of travel) of δν = −|v0r|·K·z.
    pub gain: SMatrix<T, 2, D>,
    /// X, the Riccati solution: zᵀXz is the cost to go.
    pub cost: SMatrix<T, D, D>,
}

/// The LQ chain law on a reference source `S`.
#[derive(Debug, Clone, Copy)]
pub struct ChainLqController<T, const N: usize, const D: usize, S> {
    model: NTrailerModel<T, N, D>,
    config: ChainLqConfig<T, N>,
    source: S,
    weight_q: SMatrix<T, D, D>,
    inv_r: Vector2<T>,
}

impl<T: Real, const N: usize, const D: usize, S: ChainReferenceSource<T, N, D>>
    ChainLqController<T, N, D, S>
{
    /// Validates `config` and builds the controller.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field.
    pub fn new(config: ChainLqConfig<T, N>, source: S) -> Result<Self, Error> {
        config.validate()?;
        let model = NTrailerModel::new(config.params)?;
        let w = &config.weights;
        // T maps z = (e_s, e_d, δθ_N, …, δθ_0) to (e_s, e_d, δθ_N, δψ_N, …, δψ_1), δψ at row k+1
        // for the trailer of coordinate k: δψ_k = δθ_{k+1} − δθ_k.
        let mut t = SMatrix::<T, D, D>::zeros();
        let mut size = SVector::<T, D>::zeros();
        t[(0, 0)] = T::one();
        t[(1, 1)] = T::one();
        t[(2, 2)] = T::one();
        size[0] = w.along_m;
        size[1] = w.lateral_m;
        size[2] = w.heading_rad;
        for k in 2..D - 1 {
            t[(k + 1, k + 1)] = T::one();
            t[(k + 1, k)] = -T::one();
            size[k + 1] = w.hitch_rad;
        }
        let diag = SMatrix::<T, D, D>::from_diagonal(&size.map(|s| T::one() / (s * s)));
        let weight_q = t.transpose() * diag * t;
        let inv_r = Vector2::new(w.speed_ratio * w.speed_ratio, w.turn_per_m * w.turn_per_m);
        Ok(Self { model, config, source, weight_q, inv_r })
    }

    /// The controller's nominal chain.
    pub fn model(&self) -> &NTrailerModel<T, N, D> {
        &self.model
    }

    /// The reference source.
    pub fn source(&self) -> &S {
        &self.source
    }

    /// The LQ design for the reference at `t_s`.
    ///
    /// # Errors
    /// The source's errors; [`Error::Singular`] where the Riccati equation has no stabilising
    /// solution.
    pub fn reference(&self, t_s: T) -> Result<LqReference<T, D>, Error> {
        let (chain, direction) = self.source.chain_reference(&self.model, t_s)?;
        self.design(chain, direction)
    }

    /// The LQ gain and cost for `chain` driven in `direction`.
    ///
    /// # Errors
    /// [`Error::Singular`] where the Riccati equation has no stabilising solution.
    pub fn design(
        &self,
        chain: ChainReference<T, D>,
        direction: Direction,
    ) -> Result<LqReference<T, D>, Error> {
        let sign = match direction {
            Direction::Forward => T::one(),
            Direction::Reverse => -T::one(),
        };
        let (a_hat, b_hat) = error_linearisation(&self.model, &ChainTrig::new(&chain.q));
        // G = B̂·R⁻¹·B̂ᵀ with R diagonal.
        let b_scaled = SMatrix::<T, D, 2>::from_fn(|i, j| b_hat[(i, j)] * self.inv_r[j]);
        let g = b_scaled * b_hat.transpose();
        let cost = solve_care(&(a_hat * sign), &g, &self.weight_q, self.config.riccati_max_steps)?;
        let gain = b_scaled.transpose() * cost;
        Ok(LqReference { chain, sign, gain, cost })
    }

    /// One update at the design `r` on the measured configuration q and velocities ν.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for non-finite inputs, [`Error::HitchAngleLimit`] where some
    /// |ψ_i| exceeds `max_abs_hitch_rad`, [`Error::Singular`] for a singular B̄.
    pub fn update_with(
        &self,
        r: &LqReference<T, D>,
        q: &SVector<T, D>,
        t: &ChainTrig<T, D>,
        nu: &Vector2<T>,
    ) -> Result<ChainControlOutput<T, D>, Error> {
        check_state(q, t, nu, self.config.max_abs_hitch_rad)?;
        let c = &r.chain;
        let z = chain_error(q, c);
        let z_dot = chain_error_rate(&self.model, &z, t, nu, c);
        let speed = r.sign * c.v0r;
        let kz = r.gain * z;
        let nu_r = Vector2::new(c.v0r, c.omega0r);
        let mut nu_c = nu_r - kz * speed;
        let mut dnu_c = Vector2::new(c.dv0r, c.domega0r) - kz * (r.sign * c.dv0r) - r.gain * z_dot * speed;
        if let Some(g) = self.config.governor {
            let (lambda, lambda_dot) = governor_blend(&g, t, &self.model.rates(t, nu).theta_dot);
            let keep = T::one() - lambda;
            dnu_c = dnu_c * keep - nu_c * lambda_dot;
            nu_c *= keep;
        }
        let (eps, tau) = computed_torque(&self.model, t, nu, &nu_c, &dnu_c, &self.config.k_dynamic)?;
        Ok(ChainControlOutput {
            reference: *c,
            e: tractor_error(&self.model, c, q, t).e,
            lateral_error_m: lateral_error(q, c),
            nu_c,
            dnu_c,
            eps,
            tau,
            lyapunov: (z.transpose() * r.cost * z)[(0, 0)],
        })
    }
}

/// λ of the governor at the largest |ψ_i| and its rate along the motion.
fn governor_blend<T: Real, const D: usize>(
    g: &HitchGovernor<T>,
    t: &ChainTrig<T, D>,
    theta_dot: &[T; D],
) -> (T, T) {
    let mut worst = (T::zero(), T::zero());
    for k in 2..D - 1 {
        let psi = t.sp[k].atan2(t.cp[k]);
        if psi.abs() > worst.0 {
            let psi_dot = theta_dot[k + 1] - theta_dot[k];
            worst = (psi.abs(), if psi >= T::zero() { psi_dot } else { -psi_dot });
        }
    }
    let width = g.limit_rad - g.activation_rad;
    let x = (worst.0 - g.activation_rad) / width;
    if x <= T::zero() {
        return (T::zero(), T::zero());
    }
    if x >= T::one() {
        return (T::one(), T::zero());
    }
    let [value, slope, ..] = smoothstep9(x);
    (value, slope * worst.1 / width)
}

impl<T: Real, const N: usize, const D: usize, S: ChainReferenceSource<T, N, D>> ChainLaw<T, D>
    for ChainLqController<T, N, D, S>
{
    type Reference = LqReference<T, D>;

    fn law_reference(&self, t_s: T) -> Result<LqReference<T, D>, Error> {
        self.reference(t_s)
    }

    fn law_update(
        &self,
        r: &LqReference<T, D>,
        q: &SVector<T, D>,
        t: &ChainTrig<T, D>,
        nu: &Vector2<T>,
    ) -> Result<ChainControlOutput<T, D>, Error> {
        self.update_with(r, q, t, nu)
    }
}
