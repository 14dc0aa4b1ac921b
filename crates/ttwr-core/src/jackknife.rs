//! Jackknife protection: a hitch-angle governor that keeps |ψ| below a limit by modifying the
//! kinematic command u_c before the dynamic controller tracks it (docs/reverse.md, §3).
//!
//! Below the activation angle the command passes through untouched (bit for bit). Between the
//! activation angle ψ_on and the limit ψ_lim a blend λ(|ψ|) rises smoothly from 0 to 1; it
//! slows a reversing command, u1 ← (1 − λ)·u1c, and replaces the tractor's yaw rate by one that
//! drives |ψ| back toward ψ_on, so that at |ψ| = ψ_lim the hitch angle's rate points inward
//! whatever the tracking law asked for.

use crate::error::Error;
use crate::kinematic_law::KinematicOutput;
use crate::kinematics::Trig;
use crate::math::{Real, lit, wrap_angle};
use crate::{Configuration, Velocity};

/// The governor's settings (with the `serde` feature: a table with these field names).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields, bound(deserialize = "T: Real + serde::Deserialize<'de>"))
)]
pub struct JackknifeGuard<T> {
    /// |ψ| below which the command is untouched \[rad\] (default 0.6).
    pub activation_psi_rad: T,
    /// The hitch-angle limit |ψ| is kept below \[rad\] (default 0.9; below the law's own domain
    /// limit `max_abs_psi_rad`).
    pub limit_psi_rad: T,
    /// Rate at which the override drives ψ back toward the activation angle [1/s] (default 2).
    pub recovery_rate_per_s: T,
}

impl<T: Real> Default for JackknifeGuard<T> {
    fn default() -> Self {
        Self { activation_psi_rad: lit(0.6), limit_psi_rad: lit(0.9), recovery_rate_per_s: lit(2.0) }
    }
}

impl<T: Real> JackknifeGuard<T> {
    /// Checks 0 < activation < limit < π/2 and a positive recovery rate.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), Error> {
        let on = self.activation_psi_rad;
        let lim = self.limit_psi_rad;
        if !(on.is_finite() && on > T::zero()) {
            return Err(Error::InvalidParameter { name: "jackknife.activation_psi_rad" });
        }
        if !(lim.is_finite() && lim > on && lim < T::frac_pi_2()) {
            return Err(Error::InvalidParameter { name: "jackknife.limit_psi_rad" });
        }
        let k = self.recovery_rate_per_s;
        if !(k.is_finite() && k > T::zero()) {
            return Err(Error::InvalidParameter { name: "jackknife.recovery_rate_per_s" });
        }
        Ok(())
    }

    /// The blend λ(|ψ|) ∈ [0, 1] and dλ/d|ψ|: a cubic smoothstep from ψ_on to ψ_lim (C¹, so the
    /// guarded command has a derivative everywhere).
    pub fn blend(&self, abs_psi_rad: T) -> (T, T) {
        let width = self.limit_psi_rad - self.activation_psi_rad;
        let s = (abs_psi_rad - self.activation_psi_rad) / width;
        if s <= T::zero() {
            return (T::zero(), T::zero());
        }
        if s >= T::one() {
            return (T::one(), T::zero());
        }
        let (two, three, six): (T, T, T) = (lit(2.0), lit(3.0), lit(6.0));
        (s * s * (three - two * s), six * s * (T::one() - s) / width)
    }

    /// The guarded command: `out` unchanged where |ψ| ≤ ψ_on, otherwise u_c, u̇_c replaced by
    /// the governed command and its exact derivative along q̇ = S(q)·u (`u` the measured
    /// velocity, `trig` = `Trig::new(q)`, `d_m` the trailer length).
    pub fn apply(
        &self,
        out: &KinematicOutput<T>,
        q: &Configuration<T>,
        trig: &Trig<T>,
        u: &Velocity<T>,
        d_m: T,
    ) -> KinematicOutput<T> {
        let psi = wrap_angle(q[3] - q[2]);
        if psi.abs() <= self.activation_psi_rad {
            return *out;
        }
        let (lambda, dlambda_dabs) = self.blend(psi.abs());
        let sign = if psi > T::zero() { T::one() } else { -T::one() };
        let one = T::one();
        let tp = trig.sp / trig.cp;
        let inv_d = one / d_m;
        // Rates along the actual motion, as the law's own u̇_c.
        let psi_dot = u[1] - u[0] * tp * inv_d;
        let tp_dot = (one + tp * tp) * psi_dot;
        let lambda_dot = dlambda_dabs * sign * psi_dot;
        let (u1c, u2c) = (out.u_c[0], out.u_c[1]);
        let (du1c, du2c) = (out.du_c[0], out.du_c[1]);
        // Only a reversing command is slowed: forward motion contracts ψ by itself.
        let (u1g, du1g) = if u1c < T::zero() {
            ((one - lambda) * u1c, (one - lambda) * du1c - lambda_dot * u1c)
        } else {
            (u1c, du1c)
        };
        let k = self.recovery_rate_per_s;
        let excess = psi - sign * self.activation_psi_rad;
        // The yaw rate that gives ψ̇ = −k·(ψ − ψ_on·sgn ψ) at the commanded u1.
        let recover = u1g * tp * inv_d - k * excess;
        let recover_dot = (du1g * tp + u1g * tp_dot) * inv_d - k * psi_dot;
        let u2g = (one - lambda) * u2c + lambda * recover;
        let du2g = (one - lambda) * du2c - lambda_dot * u2c + lambda_dot * recover + lambda * recover_dot;
        KinematicOutput { u_c: Velocity::new(u1g, u2g), du_c: Velocity::new(du1g, du2g), ..*out }
    }
}
