//! The off-axle correction of the kinematic law (docs/robust.md, §4).
//!
//! With the hitch H a distance d0 behind the tractor axle, the trailer is towed by H, whose
//! velocity v_H = v0·e(θ0) − d0·ω0·e⊥(θ0) is not along the tractor: it makes the angle
//! −atan2(d0·ω0, v0) with it. The trailer's own kinematics are those of an on-axle trailer whose
//! "tractor heading" is the direction of v_H:
//!
//!   u1 = v0·cos ψ + d0·ω0·sin ψ,   θ̇1 = u1·tan(ψ − χ)/d1,   χ = atan2(d0·ω0, v0).
//!
//! The kinematic law (15)–(18) is written for χ = 0. Along the reference the skew is the known
//! function χr(t) = atan2(d0·ω0r, v0r) (ω0r = u2r, v0r = u1r·√(1 + tan²ψr)), so the law is fed the
//! shifted hitch angle ψ − χr(t) and its yaw-rate command is shifted back by χ̇r. Near the
//! reference the remaining mismatch χ − χr is proportional to the velocity error, which the inner
//! loop removes; with d0 = 0 the correction vanishes and the law is the paper's.

use crate::error::Error;
use crate::math::{Real, lit};
use crate::reference::Reference;

/// χr = atan2(d0·u2r, v0r) at one reference sample.
pub fn reference_skew_rad<T: Real>(r: &Reference<T>, d0_m: T) -> T {
    let v0r = r.u1r * (T::one() + r.tan_psi_r * r.tan_psi_r).sqrt();
    (d0_m * r.u2r).atan2(v0r)
}

/// χr and χ̇r at `t_s`, the rate by a central difference of the (smooth, analytic) reference
/// over ±`half_step_s`.
///
/// # Errors
/// The reference's errors at t ± half_step.
pub fn skew_and_rate<T: Real>(
    reference: impl Fn(T) -> Result<Reference<T>, Error>,
    now: &Reference<T>,
    d0_m: T,
    half_step_s: T,
) -> Result<(T, T), Error> {
    let skew = reference_skew_rad(now, d0_m);
    let before = reference_skew_rad(&reference(now.t_s - half_step_s)?, d0_m);
    let after = reference_skew_rad(&reference(now.t_s + half_step_s)?, d0_m);
    Ok((skew, (after - before) / (half_step_s * lit(2.0))))
}
