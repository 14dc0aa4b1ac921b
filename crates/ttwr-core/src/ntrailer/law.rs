//! The chain's tracking law, a cascade (derivation: `docs/ntrailer.md`):
//!
//! 1. the flatness map turns the last trailer's reference P_N(t) into the tractor's reference
//!    pose (P0r, θ0r) and velocities ν_r = (v0r, ω0r) — the one trajectory of the tractor that
//!    drags the whole chain exactly along the reference;
//! 2. a Lyapunov tracking law for the tractor (a unicycle) gives the velocity command ν_c and
//!    its exact time derivative ν̇_c;
//! 3. computed torque on the reduced dynamics (FLDC's structure, (52) in ν):
//!    τ = B̄⁻¹(M̄1·(ν̇_c + K·(ν_c − ν)) + M̄2·ν + C̄).
//!
//! Going forward, each trailer's heading obeys θ̇_i = |Ṗ_{i−1}|·sin(α_{i−1} − θ_i)/L_i with α the
//! direction of motion of the hitch: it contracts onto the reference hitch angle, so once the
//! tractor tracks its reference the trailers converge in cascade. Reversing is unstable and
//! outside this law (it refuses a reverse reference).

use nalgebra::{SVector, Vector2, Vector3};

use super::dynamics::ChainReducedNu;
use super::flat::{ChainReference, ChainReferenceConfig, FlatJet};
use super::kinematics::ChainTrig;
use super::model::{NTrailerModel, NTrailerParams};
use crate::Torque;
use crate::error::Error;
use crate::math::{Real, lit, wrap_angle};
use crate::reference::Direction;

/// Gains of the tractor's tracking law: v_c = v_r cos e_θ + k_x e_x,
/// ω_c = ω_r + v_r (k_y e_y + k_θ sin e_θ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TractorGains<T> {
    /// k_x [1/s], along-track.
    pub k_x_per_s: T,
    /// k_y [1/m²], cross-track.
    pub k_y_per_m2: T,
    /// k_θ [1/m], heading.
    pub k_theta_per_m: T,
}

impl<T: Real> Default for TractorGains<T> {
    /// k_x = 4 /s; k_y = 400 /m² and k_θ = 40 /m: the cross-track error then behaves as
    /// s² + v_r·k_θ·s + v_r²·k_y, critically damped (k_θ = 2√k_y) at 20·v_r rad/s.
    fn default() -> Self {
        Self { k_x_per_s: lit(4.0), k_y_per_m2: lit(400.0), k_theta_per_m: lit(40.0) }
    }
}

/// Everything that configures a chain controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainControllerConfig<T, const N: usize> {
    /// The controller's (nominal) chain.
    pub params: NTrailerParams<T, N>,
    /// The tractor law's gains.
    pub gains: TractorGains<T>,
    /// K = diag(k_v0, k_ω0) of the computed torque [1/s], default (20, 20) as Table II.
    pub k_dynamic: [T; 2],
    /// Minimum speed of the last axle's reference [m/s].
    pub min_ref_speed_mps: T,
    /// Largest |ψ_i| the controller accepts before it reports a jackknife \[rad\] (default 1.5).
    pub max_abs_hitch_rad: T,
}

impl<T: Real, const N: usize> ChainControllerConfig<T, N> {
    /// The paper's vehicle with N copies of its trailer and the default gains.
    pub fn paper_chain() -> Self {
        Self {
            params: NTrailerParams::paper_chain(),
            gains: TractorGains::default(),
            k_dynamic: [lit(20.0), lit(20.0)],
            min_ref_speed_mps: lit(1e-3),
            max_abs_hitch_rad: lit(1.5),
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), Error> {
        self.params.validate()?;
        let positive = |v: T| v.is_finite() && v > T::zero();
        for (name, v) in [
            ("gains.k_x_per_s", self.gains.k_x_per_s),
            ("gains.k_y_per_m2", self.gains.k_y_per_m2),
            ("gains.k_theta_per_m", self.gains.k_theta_per_m),
            ("k_dynamic[0]", self.k_dynamic[0]),
            ("k_dynamic[1]", self.k_dynamic[1]),
            ("min_ref_speed_mps", self.min_ref_speed_mps),
        ] {
            if !positive(v) {
                return Err(Error::InvalidParameter { name });
            }
        }
        if !(positive(self.max_abs_hitch_rad) && self.max_abs_hitch_rad < T::frac_pi_2()) {
            return Err(Error::InvalidParameter { name: "max_abs_hitch_rad" });
        }
        Ok(())
    }
}

/// Every term of one chain-controller update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainControlOutput<T, const D: usize> {
    /// The reference at this instant.
    pub reference: ChainReference<T, D>,
    /// The tractor's error (e_x, e_y, e_θ) in its own frame [m, m, rad].
    pub e: Vector3<T>,
    /// The lateral error of the last trailer in its reference frame \[m\].
    pub lateral_error_m: T,
    /// The command ν_c = (v0c, ω0c).
    pub nu_c: Vector2<T>,
    /// ν̇_c along the actual motion.
    pub dnu_c: Vector2<T>,
    /// ε = ν_c − ν.
    pub eps: Vector2<T>,
    /// τ [N·m] before any actuator saturation.
    pub tau: Torque<T>,
    /// The law's Lyapunov function: for the cascade V = (e_x² + e_y²)/2 + (1 − cos e_θ)/k_y
    /// \[m²\], the tractor law's; for the LQ law ([`super::lq_law`]) V = zᵀXz, the LQ cost to go
    /// in arc length (dimensionless).
    pub lyapunov: T,
}

/// The cascade controller of a chain on the flat output `F` (the last trailer's axle midpoint).
#[derive(Debug, Clone, Copy)]
pub struct ChainController<T, const N: usize, const D: usize, F> {
    model: NTrailerModel<T, N, D>,
    config: ChainControllerConfig<T, N>,
    reference: ChainReferenceConfig<T>,
    flat: F,
}

impl<T: Real, const N: usize, const D: usize, F: FlatJet<T>> ChainController<T, N, D, F> {
    /// Validates `config` and builds the controller.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field.
    pub fn new(config: ChainControllerConfig<T, N>, flat: F) -> Result<Self, Error> {
        config.validate()?;
        let model = NTrailerModel::new(config.params)?;
        let reference =
            ChainReferenceConfig { min_speed_mps: config.min_ref_speed_mps, direction: Direction::Forward };
        Ok(Self { model, config, reference, flat })
    }

    /// The controller's nominal chain.
    pub fn model(&self) -> &NTrailerModel<T, N, D> {
        &self.model
    }

    /// The flat output tracked.
    pub fn flat(&self) -> &F {
        &self.flat
    }

    /// The reference at `t_s`.
    ///
    /// # Errors
    /// As [`ChainReference::at`].
    pub fn reference(&self, t_s: T) -> Result<ChainReference<T, D>, Error> {
        ChainReference::at(&self.model, &self.flat, t_s, &self.reference)
    }

    /// One update at `t_s` on the measured configuration q and tractor velocities ν.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for non-finite inputs, [`Error::HitchAngleLimit`] where some
    /// |ψ_i| exceeds `max_abs_hitch_rad`, the reference's errors.
    pub fn update(
        &self,
        t_s: T,
        q: &SVector<T, D>,
        nu: &Vector2<T>,
    ) -> Result<ChainControlOutput<T, D>, Error> {
        let reference = self.reference(t_s)?;
        self.update_with(&reference, q, &ChainTrig::new(q), nu)
    }

    /// As [`ChainController::update`] with the reference and the trigonometry of q given
    /// (an RK4 step evaluates the reference once for both midpoint stages).
    ///
    /// # Errors
    /// As [`ChainController::update`].
    pub fn update_with(
        &self,
        r: &ChainReference<T, D>,
        q: &SVector<T, D>,
        t: &ChainTrig<T, D>,
        nu: &Vector2<T>,
    ) -> Result<ChainControlOutput<T, D>, Error> {
        check_state(q, t, nu, self.config.max_abs_hitch_rad)?;
        let TractorGains { k_x_per_s: kx, k_y_per_m2: ky, k_theta_per_m: kth } = self.config.gains;
        let TractorError { e, sin_e_theta: se, cos_e_theta: ce } = tractor_error(&self.model, r, q, t);
        let (ex, ey) = (e[0], e[1]);
        let (v0, omega0) = (nu[0], nu[1]);
        let (vr, omega_r) = (r.v0r, r.omega0r);
        let v_c = vr * ce + kx * ex;
        let omega_c = omega_r + vr * (ky * ey + kth * se);
        // Error rates along the actual motion: P0 moves at v0 along e(θ0), turning at ω0.
        let ex_dot = omega0 * ey - v0 + vr * ce;
        let ey_dot = -omega0 * ex + vr * se;
        let e_theta_dot = omega_r - omega0;
        let v_c_dot = r.dv0r * ce - vr * se * e_theta_dot + kx * ex_dot;
        let omega_c_dot =
            r.domega0r + r.dv0r * (ky * ey + kth * se) + vr * (ky * ey_dot + kth * ce * e_theta_dot);
        let nu_c = Vector2::new(v_c, omega_c);
        let dnu_c = Vector2::new(v_c_dot, omega_c_dot);
        let (eps, tau) = computed_torque(&self.model, t, nu, &nu_c, &dnu_c, &self.config.k_dynamic)?;
        Ok(ChainControlOutput {
            reference: *r,
            e,
            lateral_error_m: lateral_error(q, r),
            nu_c,
            dnu_c,
            eps,
            tau,
            lyapunov: (ex * ex + ey * ey) * lit(0.5) + (T::one() - ce) / ky,
        })
    }
}

/// The tractor's error (e_x, e_y, e_θ) in its own frame against the reference pose (P0r, θ0r),
/// with sin e_θ and cos e_θ (by the difference formulas: no further trigonometry).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct TractorError<T> {
    pub(super) e: Vector3<T>,
    pub(super) sin_e_theta: T,
    pub(super) cos_e_theta: T,
}

pub(super) fn tractor_error<T: Real, const N: usize, const D: usize>(
    model: &NTrailerModel<T, N, D>,
    r: &ChainReference<T, D>,
    q: &SVector<T, D>,
    t: &ChainTrig<T, D>,
) -> TractorError<T> {
    let [x0, y0, _] = model.tractor_pose(q, t);
    let (s0, c0) = (t.s[D - 1], t.c[D - 1]);
    let (sr, cr) = r.sin_cos_th0r;
    let (dx, dy) = (r.p0[0] - x0, r.p0[1] - y0);
    let se = sr * c0 - cr * s0;
    let ce = cr * c0 + sr * s0;
    TractorError {
        e: Vector3::new(c0 * dx + s0 * dy, -s0 * dx + c0 * dy, wrap_angle(se.atan2(ce))),
        sin_e_theta: se,
        cos_e_theta: ce,
    }
}

/// The last trailer's lateral error in its reference frame \[m\].
pub(super) fn lateral_error<T: Real, const D: usize>(q: &SVector<T, D>, r: &ChainReference<T, D>) -> T {
    let (sn, cn) = r.q[2].sin_cos_fast();
    -sn * (q[0] - r.q[0]) + cn * (q[1] - r.q[1])
}

/// Computed torque on the reduced dynamics in ν, FLDC's structure (52):
/// τ = B̄⁻¹(M̄1·(ν̇_c + K·ε) + M̄2·ν + C̄) with ε = ν_c − ν; returns (ε, τ).
///
/// # Errors
/// [`Error::Singular`] for a singular B̄, [`Error::NonFinite`] for a non-finite torque.
pub(super) fn computed_torque<T: Real, const N: usize, const D: usize>(
    model: &NTrailerModel<T, N, D>,
    t: &ChainTrig<T, D>,
    nu: &Vector2<T>,
    nu_c: &Vector2<T>,
    dnu_c: &Vector2<T>,
    k_dynamic: &[T; 2],
) -> Result<(Vector2<T>, Torque<T>), Error> {
    let eps = nu_c - nu;
    let k = Vector2::new(k_dynamic[0], k_dynamic[1]);
    let reduced = ChainReducedNu::new(model, t, nu);
    let tau = reduced.torque(nu, &(dnu_c + k.component_mul(&eps)))?;
    if !tau.iter().all(|v| v.is_finite()) {
        return Err(Error::NonFinite { what: "chain torque command" });
    }
    Ok((eps, tau))
}

/// Refuses a non-finite state and a hitch angle beyond `max_abs_hitch_rad` at any hitch.
///
/// # Errors
/// [`Error::NonFinite`], [`Error::HitchAngleLimit`].
pub(super) fn check_state<T: Real, const D: usize>(
    q: &SVector<T, D>,
    t: &ChainTrig<T, D>,
    nu: &Vector2<T>,
    max_abs_hitch_rad: T,
) -> Result<(), Error> {
    if !q.iter().chain(nu.iter()).all(|v| v.is_finite()) {
        return Err(Error::NonFinite { what: "chain state (q, nu)" });
    }
    for k in 2..D - 1 {
        if t.sp[k].atan2(t.cp[k]).abs() > max_abs_hitch_rad {
            return Err(Error::HitchAngleLimit);
        }
    }
    Ok(())
}
