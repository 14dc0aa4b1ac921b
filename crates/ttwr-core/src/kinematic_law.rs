//! The Lyapunov kinematic tracking law, Sec. III.B: the error (12)–(13), the coordinates (15),
//! the control (16)–(18), its inverse to the command u_c, and the exact time derivative u̇_c
//! that the dynamic controllers (52), (57) feed forward.

use crate::error::Error;
use crate::kinematics::Trig;
use crate::math::Real;
use crate::math::{lit, wrap_angle};
use crate::reference::{Reference, ReferencePose};
use crate::{Configuration, Velocity};
use nalgebra::{Vector2, Vector4};

/// Gains of (18), Table II: k1 = 10, k2 = 35, k3 = 15 (with the `serde` feature: the array
/// `[k1, k2, k3]`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        from = "[T; 3]",
        into = "[T; 3]",
        bound(deserialize = "T: Copy + serde::Deserialize<'de>", serialize = "T: Copy + serde::Serialize")
    )
)]
pub struct KinematicGains<T> {
    /// k1, the gain on w1.
    pub k1: T,
    /// k2, the z3 gain of w2 (also weights z4 in V1 (19)).
    pub k2: T,
    /// k3, the z4 gain of w2.
    pub k3: T,
}

impl<T> From<[T; 3]> for KinematicGains<T> {
    fn from([k1, k2, k3]: [T; 3]) -> Self {
        Self { k1, k2, k3 }
    }
}

impl<T> From<KinematicGains<T>> for [T; 3] {
    fn from(g: KinematicGains<T>) -> Self {
        [g.k1, g.k2, g.k3]
    }
}

impl<T: Real> Default for KinematicGains<T> {
    fn default() -> Self {
        Self { k1: lit(10.0), k2: lit(35.0), k3: lit(15.0) }
    }
}

/// Where the law gives up: near |e_θ1| = π/2 and |ψ| = π/2 it is singular.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct DomainLimits<T> {
    /// Largest admissible |e_θ1| \[rad\] (default 1.5, about 86°).
    pub max_abs_e_theta1_rad: T,
    /// Largest admissible |ψ| = |θ0 − θ1| wrapped \[rad\] (default 1.5).
    pub max_abs_psi_rad: T,
}

impl<T: Real> Default for DomainLimits<T> {
    fn default() -> Self {
        Self { max_abs_e_theta1_rad: lit(1.5), max_abs_psi_rad: lit(1.5) }
    }
}

/// Configuration of the kinematic law: gains, domain limits and the trailer length d.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicLaw<T> {
    gains: KinematicGains<T>,
    limits: DomainLimits<T>,
    d_m: T,
    /// 1/d, which every evaluation needs.
    inv_d_m: T,
    /// cos of `limits.max_abs_e_theta1_rad`: the domain test on e_θ1 is cos e_θ1 < this, which
    /// needs no angle of the reference (|e_θ1| > limit ⟺ cos e_θ1 < cos limit on (−π, π]).
    cos_max_e_theta1: T,
}

/// Everything the law computes at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicOutput<T> {
    /// e = (e_x, e_y, e_θ1, e_θ0) of (12)–(13), angles wrapped to (−π, π].
    pub e: Vector4<T>,
    /// z of (15).
    pub z: Vector4<T>,
    /// w = (w1, w2) of (18).
    pub w: Vector2<T>,
    /// The command u_c = (u1c, u2c), the inverse of (16) at w.
    pub u_c: Velocity<T>,
    /// u̇_c, the exact derivative of u_c along the actual motion q̇ = S(q)·u.
    pub du_c: Velocity<T>,
    /// V1 of (19).
    pub v1: T,
}

/// The error (12)–(13) with the angle errors wrapped to (−π, π] (ERRATA: order e_θ1, e_θ0).
pub fn tracking_error<T: Real>(r: &Reference<T>, q: &Configuration<T>) -> Vector4<T> {
    pose_error(&r.pose(), q)
}

/// [`tracking_error`] from the reference's pose alone ([`Reference::pose_at`]).
#[inline]
pub fn pose_error<T: Real>(r: &ReferencePose<T>, q: &Configuration<T>) -> Vector4<T> {
    let (s, c) = (r.sin_th1r, r.cos_th1r);
    let dx = q[0] - r.xr;
    let dy = q[1] - r.yr;
    Vector4::new(c * dx + s * dy, -s * dx + c * dy, wrap_angle(q[2] - r.th1r), wrap_angle(q[3] - r.th0r))
}

impl<T: Real> KinematicLaw<T> {
    /// Validates the configuration.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a non-positive or non-finite gain, limit or length
    /// (limits must lie in (0, π/2)).
    pub fn new(gains: KinematicGains<T>, limits: DomainLimits<T>, d_m: T) -> Result<Self, Error> {
        let positive = |v: T| v.is_finite() && v > T::zero();
        for (name, v) in [("k1", gains.k1), ("k2", gains.k2), ("k3", gains.k3), ("d_m", d_m)] {
            if !positive(v) {
                return Err(Error::InvalidParameter { name });
            }
        }
        for (name, v) in [
            ("max_abs_e_theta1_rad", limits.max_abs_e_theta1_rad),
            ("max_abs_psi_rad", limits.max_abs_psi_rad),
        ] {
            if !(positive(v) && v < T::frac_pi_2()) {
                return Err(Error::InvalidParameter { name });
            }
        }
        let cos_max_e_theta1 = limits.max_abs_e_theta1_rad.cos();
        Ok(Self { gains, limits, d_m, inv_d_m: T::one() / d_m, cos_max_e_theta1 })
    }

    /// The gains.
    pub fn gains(&self) -> &KinematicGains<T> {
        &self.gains
    }

    /// Evaluates the law at reference `r`, configuration `q` and measured velocity `u`
    /// (u only enters u̇_c).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite q or u; [`Error::TrailerHeadingErrorLimit`] or
    /// [`Error::HitchAngleLimit`] outside the domain; [`Error::ReferenceSpeedTooLow`] if u1r = 0 without the reference
    /// being at rest ([`Reference::is_standstill`]).
    pub fn evaluate(
        &self,
        r: &Reference<T>,
        q: &Configuration<T>,
        u: &Velocity<T>,
    ) -> Result<KinematicOutput<T>, Error> {
        self.evaluate_trig(r, q, &Trig::new(q), u)
    }

    /// As [`KinematicLaw::evaluate`] with the trigonometry of q already evaluated (`trig` must be
    /// `Trig::new(q)`): the law then needs no further sine or cosine.
    ///
    /// # Errors
    /// As [`KinematicLaw::evaluate`].
    #[inline(always)]
    pub fn evaluate_trig(
        &self,
        r: &Reference<T>,
        q: &Configuration<T>,
        trig: &Trig<T>,
        u: &Velocity<T>,
    ) -> Result<KinematicOutput<T>, Error> {
        if !q.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite { what: "configuration q" });
        }
        if !u.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite { what: "velocity u" });
        }
        // At rest every term of the law is finite and the command is zero (docs/reverse.md, §4);
        // a zero speed with non-zero rates is not a reference.
        if r.u1r == T::zero() && !r.is_standstill() {
            return Err(Error::ReferenceSpeedTooLow);
        }
        let e = tracking_error(r, q);
        // sin, cos of e_θ1 = θ1 − θ1r by the difference formulas; of ψ from the configuration.
        let s = trig.s1 * r.cos_th1r - trig.c1 * r.sin_th1r;
        let c = trig.c1 * r.cos_th1r + trig.s1 * r.sin_th1r;
        // |e_θ1| > limit, by its cosine: a reference without angles
        // ([`Reference::at_without_angles`]) has the same domain. c is finite: q is, and so are
        // the reference's sine and cosine.
        if c < self.cos_max_e_theta1 {
            return Err(Error::TrailerHeadingErrorLimit);
        }
        let psi = wrap_angle(q[3] - q[2]);
        if psi.abs() > self.limits.max_abs_psi_rad {
            return Err(Error::HitchAngleLimit);
        }
        let KinematicGains { k1, k2, k3 } = self.gains;
        let (one, two, three): (T, T, T) = (T::one(), lit(2.0), lit(3.0));
        let (ex, ey) = (e[0], e[1]);
        // tan ψ as the reduced dynamics compute it (sin ψ·sec ψ), so that one division serves both.
        let (tp, _) = trig.tan_sec_psi()?;
        let (tr, tr_dot, tr_ddot) = (r.tan_psi_r, r.dtan_psi_r, r.ddtan_psi_r);
        let (u1r, omega1r) = (r.u1r, r.omega1r);
        let inv_c = one / c;
        let inv_c2 = inv_c * inv_c;
        let inv_c3 = inv_c2 * inv_c;
        let inv_c4 = inv_c2 * inv_c2;
        let inv_d = self.inv_d_m;

        // Coordinates (15).
        let z3 = s * inv_c;
        let n4 = tp - c * tr;
        let z4 = n4 * inv_c3 * inv_d + ey;

        // Rates along the actual motion q̇ = S(q)·u (error dynamics (14) with ω1r, ERRATA 3).
        let (u1, u2) = (u[0], u[1]);
        let th1_dot = u1 * tp * inv_d;
        let psi_dot = u2 - th1_dot;
        let ex_dot = omega1r * ey + u1 * c - u1r;
        let ey_dot = -omega1r * ex + u1 * s;
        let e_dot = th1_dot - omega1r;
        let c_dot = -s * e_dot;
        let s_dot = c * e_dot;
        let tp_dot = (one + tp * tp) * psi_dot;
        let z3_dot = e_dot * inv_c2;
        let n4_dot = tp_dot - c_dot * tr - c * tr_dot;
        let z4_dot = (n4_dot * inv_c3 - three * n4 * c_dot * inv_c4) * inv_d + ey_dot;

        // Control (18) and its derivative.
        let q3 = one + z3 * z3;
        let q3_dot = two * z3 * z3_dot;
        let k1_term = ex + z3 * (z4 + q3 * tr * inv_d);
        let k1_term_dot =
            ex_dot + z3_dot * (z4 + q3 * tr * inv_d) + z3 * (z4_dot + (q3_dot * tr + q3 * tr_dot) * inv_d);
        let speed = u1r.abs();
        let speed_dot = if u1r > T::zero() { r.du1r } else { -r.du1r };
        let w1 = -k1 * speed * k1_term;
        let w1_dot = -k1 * (speed_dot * k1_term + speed * k1_term_dot);
        let w2 = -k2 * u1r * z3 - k3 * speed * z4;
        let w2_dot = -k2 * (r.du1r * z3 + u1r * z3_dot) - k3 * (speed_dot * z4 + speed * z4_dot);

        // Inverse of (16): u1c from w1; u2c solves ż4 = w2, affine in u2 (ERRATA).
        let u1c = (w1 + u1r) * inv_c;
        let u1c_dot = (w1_dot + r.du1r) * inv_c - (w1 + u1r) * c_dot * inv_c2;
        let th1_dot_c = u1c * tp * inv_d;
        let e_dot_c = th1_dot_c - omega1r;
        let ey_dot_c = -omega1r * ex + u1c * s;
        let g_e = (three * tp * s * inv_c4 - two * tr * s * inv_c3) * inv_d;
        let g_t = -inv_c2 * inv_d;
        let coef = (one + tp * tp) * inv_c3 * inv_d;
        let rest = g_e * e_dot_c + g_t * tr_dot + ey_dot_c;
        let inv_coef = one / coef;
        let u2c = th1_dot_c + (w2 - rest) * inv_coef;

        let th1_dot_c_dot = (u1c_dot * tp + u1c * tp_dot) * inv_d;
        let e_dot_c_dot = th1_dot_c_dot - r.domega1r;
        let ey_dot_c_dot = -r.domega1r * ex - omega1r * ex_dot + u1c_dot * s + u1c * s_dot;
        let inv_c5 = inv_c4 * inv_c;
        let g_e_dot = (three * (tp_dot * s + tp * s_dot) * inv_c4
            - lit::<T>(12.0) * tp * s * c_dot * inv_c5
            - two * (tr_dot * s + tr * s_dot) * inv_c3
            + lit::<T>(6.0) * tr * s * c_dot * inv_c4)
            * inv_d;
        let g_t_dot = two * c_dot * inv_c3 * inv_d;
        let rest_dot =
            g_e_dot * e_dot_c + g_e * e_dot_c_dot + g_t_dot * tr_dot + g_t * tr_ddot + ey_dot_c_dot;
        let coef_dot = (two * tp * tp_dot * inv_c3 - three * (one + tp * tp) * c_dot * inv_c4) * inv_d;
        let u2c_dot =
            th1_dot_c_dot + ((w2_dot - rest_dot) * coef - (w2 - rest) * coef_dot) * (inv_coef * inv_coef);

        let v1 = (ex * ex + ey * ey + z3 * z3 + z4 * z4 / k2) * lit(0.5);
        let out = KinematicOutput {
            e,
            z: Vector4::new(ex, ey, z3, z4),
            w: Vector2::new(w1, w2),
            u_c: Velocity::new(u1c, u2c),
            du_c: Velocity::new(u1c_dot, u2c_dot),
            v1,
        };
        if !(out.u_c.iter().chain(out.du_c.iter()).all(|v| v.is_finite())) {
            return Err(Error::NonFinite { what: "kinematic command" });
        }
        Ok(out)
    }
}
