//! The off-axle correction of the kinematic law (docs/robust.md, §6).
//!
//! With the hitch H a distance d0 behind the tractor axle, the trailer is towed by H, whose
//! velocity v_H = v0·e(θ0) − d0·ω0·e⊥(θ0) is not along the tractor: it makes the angle
//! χ = atan2(d0·ω0, v0) with it. The trailer's own kinematics are those of an on-axle trailer
//! whose "tractor heading" is the direction of v_H:
//!
//!   u1 = v0·cos ψ + d0·ω0·sin ψ,   θ̇1 = u1·tan(ψ − χ)/d1.
//!
//! The kinematic law (15)–(18) is written for χ = 0. Along the reference the skew χr(t) that the
//! tractor must hold is known in advance ([`skew_by_stable_inversion`]), so the law is fed the
//! hitch angle ψ − χr(t) and its yaw-rate command is shifted back by χ̇r. Near the reference the
//! remaining mismatch χ − χr is proportional to the velocity error, which the inner loop removes;
//! with d0 = 0 the correction vanishes and the law is the paper's.

use crate::error::Error;
use crate::integrate::{StepTimes, rk4_step};
use crate::math::{Real, lit};
use crate::reference::Reference;

/// The largest a·h of one RK4 step of the skew dynamics (see [`skew_by_stable_inversion`]).
pub const MAX_STEP_RATE: f64 = 0.5;

/// a(t) = v0r/d0 and u2r at one reference sample: the coefficients of the skew dynamics
/// χ̇ = a·tan χ − u2r.
fn skew_coefficients<T: Real>(r: &Reference<T>, d0_m: T) -> (T, T) {
    let v0r = r.u1r * (T::one() + r.tan_psi_r * r.tan_psi_r).sqrt();
    (v0r / d0_m, r.u2r)
}

/// The skew χr(t) that the tractor must hold for the trailer to follow the reference exactly,
/// and its rate, by stable inversion of the non-minimum-phase hitch dynamics.
///
/// With ψ = ψr_on + χ (ψr_on the on-axle reference hitch angle), the tractor's yaw rate is
/// ω0 = u2r + χ̇ and the skew is tan χ = d0·ω0/v0, so χ̇ = a·tan χ − u2r with a = v0r/d0 > 0
/// (forward motion): unstable forward in time — the hitch behind the axle swings out before the
/// trailer turns. Its bounded solution is the one integrated *backward* from the future
/// (stable that way): classical RK4 in `steps` steps over the reference's next `horizon_s`,
/// started from the quasi-static value tan χ = u2r/a at the end (its error decays as e^(−a·H)).
///
/// The horizon is shortened to H = steps·[`MAX_STEP_RATE`]/a(t) where that is less than
/// `horizon_s`: the backward equation is stiff with rate a = v0r/d0, and RK4 is stable only for
/// a·h < 2.78 (a few millimetres of offset at the paper path's speed made the 0.2 s steps
/// explode). With a·h ≤ 0.5 each step is accurate to ≈ (a·h)⁵/120 and the start value's error is
/// still damped by e^(−a·H) ≤ e^(−10); a small offset's skew is then the quasi-static one, and
/// it goes to 0 continuously with d0.
///
/// # Errors
/// The reference's errors over [t, t + horizon].
pub fn skew_by_stable_inversion<T: Real>(
    reference: impl Fn(T) -> Result<Reference<T>, Error>,
    now: &Reference<T>,
    d0_m: T,
    horizon_s: T,
    steps: u32,
) -> Result<(T, T), Error> {
    let f = |coefficients: (T, T), chi: T| coefficients.0 * chi.tan() - coefficients.1;
    let steps_real = nalgebra::convert::<f64, T>(f64::from(steps.max(1)));
    let rate_now = skew_coefficients(now, d0_m).0.abs();
    let resolved_s = steps_real * lit::<T>(MAX_STEP_RATE) / rate_now;
    let horizon_s = if resolved_s < horizon_s { resolved_s } else { horizon_s };
    let h = horizon_s / steps_real;
    let half: T = lit(0.5);
    let t0 = now.t_s;
    let at = |k: u32| t0 + h * nalgebra::convert::<f64, T>(f64::from(k));
    let mut end = skew_coefficients(&reference(at(steps))?, d0_m);
    let mut chi = (end.1 / end.0).atan();
    for k in (0..steps).rev() {
        let start =
            if k == 0 { skew_coefficients(now, d0_m) } else { skew_coefficients(&reference(at(k))?, d0_m) };
        let mid_s = at(k) + h * half;
        let mid = skew_coefficients(&reference(mid_s)?, d0_m);
        // Backward in time, from t_{k+1} to t_k: dχ/d(−t) = −f, so the step "starts" at the end.
        let times = StepTimes { start_s: at(k + 1), mid_s, end_s: at(k) };
        // rk4_step asks for the later stages in order: the midpoint twice, then the end (t_k).
        let mut later_stage = 0;
        let rate = |_: T, chi: &T| {
            later_stage += 1;
            Ok::<T, Error>(-f(if later_stage < 3 { mid } else { start }, *chi))
        };
        chi = rk4_step(&chi, &-f(end, chi), h, &times, rate)?;
        end = start;
    }
    Ok((chi, f(skew_coefficients(now, d0_m), chi)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flat::{Circle, PaperPath};
    use crate::reference::ReferenceConfig;

    #[test]
    fn on_a_circle_the_skew_is_the_steady_one() {
        let circle = Circle { cx_m: 0.0, cy_m: 0.0, radius_m: 0.5, rate_radps: 0.1, phase_rad: 0.0 };
        let cfg = ReferenceConfig::new(0.17);
        let r = |t: f64| Reference::at(&circle, t, &cfg);
        let now = r(3.0).unwrap();
        let (chi, chi_dot) = skew_by_stable_inversion(r, &now, 0.04, 4.0, 20).unwrap();
        let (a, u2r) = skew_coefficients(&now, 0.04);
        assert!((chi - (u2r / a).atan()).abs() < 1e-12 && chi_dot.abs() < 1e-12, "{chi} {chi_dot}");
        assert!(
            chi > 0.0,
            "turning left, the tractor points further left than an on-axle one (psi = psi_r + chi)"
        );
    }

    #[test]
    fn the_returned_rate_is_the_derivative_of_the_skew() {
        let path = PaperPath::default();
        let cfg = ReferenceConfig::new(0.17);
        let r = |t: f64| Reference::at(&path, t, &cfg);
        for t in [5.0, 12.3, 31.0] {
            let skew = |t: f64| skew_by_stable_inversion(r, &r(t).unwrap(), 0.04, 6.0, 60).unwrap();
            let (_, rate) = skew(t);
            let fd = (skew(t + 1e-3).0 - skew(t - 1e-3).0) / 2e-3;
            assert!((rate - fd).abs() < 2e-3 * (1.0 + fd.abs()), "t = {t}: {rate} vs {fd}");
        }
    }

    #[test]
    fn a_small_offset_gives_the_finely_resolved_skew_not_an_exploding_one() {
        // At the paper path's speed a = v0r/d0 is 12–50 s⁻¹ for d0 = 1–4 mm: 0.2 s steps
        // (a·h up to 10) blew up before the horizon was bounded. The reference solution takes
        // 1 ms steps over the full 4 s (a·h ≤ 0.05).
        let path = PaperPath::default();
        let cfg = ReferenceConfig::new(0.17);
        let r = |t: f64| Reference::at(&path, t, &cfg);
        for d0 in [1e-4, 1e-3, 2.5e-3, 3.5e-3, 8e-3, 0.04] {
            for t in [3.0, 12.3, 26.0, 41.7] {
                let now = r(t).unwrap();
                let (chi, chi_dot) = skew_by_stable_inversion(r, &now, d0, 4.0, 20).unwrap();
                let (fine, fine_dot) = skew_by_stable_inversion(r, &now, d0, 4.0, 4000).unwrap();
                assert!(chi.is_finite() && chi_dot.is_finite(), "d0 = {d0}, t = {t}");
                assert!(
                    (chi - fine).abs() < 1e-5 * (1.0 + fine.abs()),
                    "d0 = {d0}, t = {t}: {chi} vs {fine}"
                );
                assert!((chi_dot - fine_dot).abs() < 1e-3 * (1.0 + fine_dot.abs()), "d0 = {d0}, t = {t}");
                let (a, u2r) = skew_coefficients(&now, d0);
                if d0 <= 1e-3 {
                    // Stiff: the skew is the quasi-static one to first order in 1/a.
                    assert!((chi - (u2r / a).atan()).abs() < 0.05 * (u2r / a).abs() + 1e-9, "d0 = {d0}");
                }
            }
        }
    }
}
