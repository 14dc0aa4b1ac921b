//! The disturbance observer's bandwidth for a plant whose inertia is not the model's
//! (docs/robust.md, §3.1).
//!
//! The observer ([`super::observer`]) reads δ_k = τ_k − G·(ν_{k+1} − ν_k)/h − b with the
//! controller's nominal G = B̄ν⁻¹M̄1ν. When the plant's G_true differs, part of the torque the
//! controller applies comes back as "disturbance": δ_k = (1 − ρ)·τ_k with ρ = G/G_true, and the
//! observer, which cancels δ̂, closes a loop through the plant that the design of §3 (ρ = 1,
//! block-triangular) does not have. Linearised on one channel of the velocity loop at period h,
//! with ε = ν − ν_c and everything in units of the nominal acceleration (τ/G):
//!
//!   c_k = −K_d·ε_k + δ̂_k + h·δ̂̇_k                     (the applied torque over G)
//!   ε_{k+1} = ε_k + h·ρ·c_k
//!   r_k = (1 − ρ)·c_k − (δ̂_k + h·δ̂̇_k)                 (the observer's residual)
//!   δ̂_{k+1} = δ̂_k + h·δ̂̇_k + α·r_k,   δ̂̇_{k+1} = δ̂̇_k + (β/h)·r_k
//!
//! At ρ = 1 its poles are e^(−K·h) and the observer's double pole p = e^(−ω_o·h). At 33 ms and
//! ω_o = 50 rad/s a plant with 50 % less inertia than the model (ρ = 2) has a spectral radius of
//! 2.4: unstable, the supervisor then keeps such plants alive but off the path. At 1 ms the same
//! loop is stable for every ρ in [2/3, 2].
//!
//! [`bandwidth_for_inertia_uncertainty`] picks the ω_o in (0, ω_max] that maximises the
//! worst-case decay rate σ = −ln(spectral radius)/h over G_true/G ∈ [1 − u, 1 + u], both
//! channels; u = 0 returns ω_max itself. Everything here is closed-form arithmetic on 3×3
//! matrices (no allocation), so the firmware can design its own observer.

use nalgebra::Matrix3;

use crate::math::{Real, lit};

/// How many inertia ratios G_true/G the worst case is taken over (evenly spaced over
/// [1 − u, 1 + u], odd so that the nominal plant is one of them).
pub const RATIO_SAMPLES: u32 = 33;

/// The grid of bandwidths searched before refinement: ω_max·10^(−3·i/(N − 1)), i = 0 … N − 1.
pub const BANDWIDTH_GRID: u32 = 61;

/// The one-period transition matrix of the linearised inner loop (module docs), state
/// (ε, δ̂, δ̂̇), for the discrete velocity gain `kd_per_s` (K_d), the observer bandwidth, the
/// period and the ratio ρ = G/G_true of the nominal to the plant's inertia.
pub fn inner_loop_matrix<T: Real>(kd_per_s: T, bandwidth_radps: T, period_s: T, rho: T) -> Matrix3<T> {
    let h = period_s;
    let one = T::one();
    let p = (-bandwidth_radps * h).exp();
    let (alpha, beta) = (one - p * p, (one - p) * (one - p));
    // Each row as the coefficients on (ε, δ̂, δ̂̇) of the quantity it names.
    let c = [-kd_per_s, one, h];
    let predicted = [T::zero(), one, h];
    let residual: [T; 3] = core::array::from_fn(|i| (one - rho) * c[i] - predicted[i]);
    let eps_next: [T; 3] = core::array::from_fn(|i| if i == 0 { one } else { T::zero() } + h * rho * c[i]);
    let est_next: [T; 3] = core::array::from_fn(|i| predicted[i] + alpha * residual[i]);
    let rate_next: [T; 3] =
        core::array::from_fn(|i| if i == 2 { one } else { T::zero() } + beta / h * residual[i]);
    Matrix3::from_fn(|row, col| match row {
        0 => eps_next[col],
        1 => est_next[col],
        _ => rate_next[col],
    })
}

/// Whether every root of z³ + a2·z² + a1·z + a0 lies strictly inside the unit circle (Jury's
/// conditions for a cubic).
pub fn cubic_is_schur_stable<T: Real>(a2: T, a1: T, a0: T) -> bool {
    let one = T::one();
    one + a2 + a1 + a0 > T::zero()
        && one - a2 + a1 - a0 > T::zero()
        && a0.abs() < one
        && (a0 * a2 - a1).abs() < one - a0 * a0
}

/// The spectral radius of a 3×3 matrix: the smallest r with every root of its characteristic
/// polynomial inside |z| < r, found by bisection on Jury's test of P(r·z)/r³ (robust where
/// closed-form cubic roots lose accuracy at repeated roots).
pub fn spectral_radius<T: Real>(a: &Matrix3<T>) -> T {
    let m = |r: usize, c: usize| a[(r, c)];
    let minors = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0) + m(0, 0) * m(2, 2) - m(0, 2) * m(2, 0)
        + m(1, 1) * m(2, 2)
        - m(1, 2) * m(2, 1);
    let (a2, a1, a0) = (-a.trace(), minors, -a.determinant());
    let one = T::one();
    // Cauchy's bound: every root has |z| < 1 + max |a_i|.
    let mut high = one + a2.abs().max(a1.abs()).max(a0.abs());
    let mut low = T::zero();
    let half: T = lit(0.5);
    for _ in 0..60 {
        let r = (low + high) * half;
        if r <= low || r >= high {
            break;
        }
        if cubic_is_schur_stable(a2 / r, a1 / (r * r), a0 / (r * r * r)) {
            high = r;
        } else {
            low = r;
        }
    }
    high
}

/// The worst-case decay rate σ [1/s] of the linearised inner loop over inertia ratios
/// G_true/G ∈ [1 − u, 1 + u] and both channels: −ln(ρ_max)/h for the largest spectral radius.
/// Negative means some plant in the range is unstable.
pub fn worst_case_decay_rate_per_s<T: Real>(
    kd_per_s: [T; 2],
    bandwidth_radps: T,
    period_s: T,
    inertia_uncertainty: T,
) -> T {
    let one = T::one();
    let last = nalgebra::convert::<f64, T>(f64::from(RATIO_SAMPLES - 1));
    let mut worst = T::zero();
    for i in 0..RATIO_SAMPLES {
        let s =
            inertia_uncertainty * (lit::<T>(2.0) * nalgebra::convert::<f64, T>(f64::from(i)) / last - one);
        let rho = one / (one + s);
        for kd in kd_per_s {
            worst = worst.max(spectral_radius(&inner_loop_matrix(kd, bandwidth_radps, period_s, rho)));
        }
    }
    -worst.ln() / period_s
}

/// The observer bandwidth in (0, `max_bandwidth_radps`] that maximises
/// [`worst_case_decay_rate_per_s`]: a geometric grid of [`BANDWIDTH_GRID`] values over three
/// decades below the maximum, then golden-section refinement between the best value's
/// neighbours. `inertia_uncertainty` = 0 (or a best value at the top of the grid) returns
/// `max_bandwidth_radps` exactly, so a controller at a short period keeps its designed observer
/// bit for bit.
pub fn bandwidth_for_inertia_uncertainty<T: Real>(
    max_bandwidth_radps: T,
    kd_per_s: [T; 2],
    period_s: T,
    inertia_uncertainty: T,
) -> T {
    if inertia_uncertainty <= T::zero() {
        return max_bandwidth_radps;
    }
    let decay = |w: T| worst_case_decay_rate_per_s(kd_per_s, w, period_s, inertia_uncertainty);
    let step: T =
        lit::<T>(10.0).powf(lit::<T>(-3.0) / nalgebra::convert::<f64, T>(f64::from(BANDWIDTH_GRID - 1)));
    let mut best = (0u32, max_bandwidth_radps, decay(max_bandwidth_radps));
    let mut w = max_bandwidth_radps;
    for i in 1..BANDWIDTH_GRID {
        w *= step;
        let d = decay(w);
        if d > best.2 {
            best = (i, w, d);
        }
    }
    if best.0 == 0 {
        return max_bandwidth_radps;
    }
    // Golden section on [best·step, best/step], clipped to the maximum.
    let (mut low, mut high) = (best.1 * step, (best.1 / step).min(max_bandwidth_radps));
    let ratio: T = lit(0.618_033_988_749_894_9);
    let mut x1 = high - ratio * (high - low);
    let mut x2 = low + ratio * (high - low);
    let (mut d1, mut d2) = (decay(x1), decay(x2));
    for _ in 0..24 {
        if d1 >= d2 {
            high = x2;
            x2 = x1;
            d2 = d1;
            x1 = high - ratio * (high - low);
            d1 = decay(x1);
        } else {
            low = x1;
            x1 = x2;
            d1 = d2;
            x2 = low + ratio * (high - low);
            d2 = decay(x2);
        }
    }
    let (w, d) = if d1 >= d2 { (x1, d1) } else { (x2, d2) };
    if d >= best.2 { w } else { best.1 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kd(k: f64, h: f64) -> f64 {
        (1.0 - (-k * h).exp()) / h
    }

    /// The spectral radius from nalgebra's eigenvalues, for comparison.
    fn eigen_radius(a: &Matrix3<f64>) -> f64 {
        a.complex_eigenvalues().iter().map(|e| e.norm()).fold(0.0, f64::max)
    }

    #[test]
    fn the_nominal_plant_has_the_designed_poles() {
        for h in [0.001, 0.033, 0.1] {
            for w in [5.0, 50.0] {
                let a = inner_loop_matrix(kd(20.0, h), w, h, 1.0);
                let expected = (-20.0 * h).exp().max((-w * h).exp());
                assert!((spectral_radius(&a) - expected).abs() < 1e-7, "h = {h}, w = {w}");
            }
        }
    }

    #[test]
    fn jury_bisection_agrees_with_eigenvalues_over_random_loops() {
        let mut seed = 0x2029_u64;
        let mut uniform = || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let h = 0.001 + 0.1 * uniform();
            let w = 0.5 + 80.0 * uniform();
            let rho = 0.3 + 3.0 * uniform();
            let a = inner_loop_matrix(kd(20.0, h), w, h, rho);
            let (ours, theirs) = (spectral_radius(&a), eigen_radius(&a));
            assert!(
                (ours - theirs).abs() < 1e-6 * (1.0 + theirs),
                "h {h} w {w} rho {rho}: {ours} vs {theirs}"
            );
        }
    }

    #[test]
    fn the_loop_matrix_is_the_observer_and_plant_stepped_by_hand() {
        // One period of the scalar plant G_true·ν̇ = τ (no disturbance), the law
        // τ = G·(−K_d·ε) + G·(δ̂ + h·δ̂̇) and the α–β update of observer.rs.
        let (h, w, rho, k) = (0.033, 11.0, 1.7, kd(20.0, 0.033));
        let (g, g_true) = (2.0, 2.0 / 1.7);
        let (eps, est, rate) = (0.3, -0.2, 1.5);
        let tau = g * (-k * eps + est + h * rate);
        let eps_next = eps + h * tau / g_true;
        let measured = tau - g * (eps_next - eps) / h;
        let p = (-w * h).exp();
        let (alpha, beta) = (1.0 - p * p, (1.0 - p) * (1.0 - p));
        let predicted = est * g + h * rate * g;
        let r = measured - predicted;
        let (est_next, rate_next) = ((predicted + alpha * r) / g, (rate * g + beta / h * r) / g);
        let x = inner_loop_matrix(k, w, h, rho) * nalgebra::Vector3::new(eps, est, rate);
        for (a, b) in x.iter().zip([eps_next, est_next, rate_next]) {
            assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        }
    }

    #[test]
    fn at_33_ms_the_paper_bandwidth_is_unstable_for_light_plants_and_the_design_is_not() {
        let (h, k) = (0.033, [kd(20.0, 0.033); 2]);
        assert!(spectral_radius(&inner_loop_matrix(k[0], 50.0, h, 2.0)) > 2.0);
        assert!(worst_case_decay_rate_per_s(k, 50.0, h, 0.5) < 0.0);
        let w = bandwidth_for_inertia_uncertainty(50.0, k, h, 0.5);
        assert!(w > 5.0 && w < 20.0, "{w}");
        let best = worst_case_decay_rate_per_s(k, w, h, 0.5);
        assert!(best > 5.0, "{best}");
        // A maximum: no other bandwidth of a fine grid does better (to the grid's resolution).
        for i in 1..=500 {
            let other = 0.1 * f64::from(i);
            assert!(worst_case_decay_rate_per_s(k, other, h, 0.5) <= best + 1e-3, "w = {other}");
        }
    }

    #[test]
    fn the_numbers_docs_robust_quotes() {
        // docs/robust.md §3.1: the stability boundary at 33 ms and 50 rad/s, and the designs.
        let (h, k) = (0.033, [kd(20.0, 0.033); 2]);
        let radius = |rho: f64| spectral_radius(&inner_loop_matrix(k[0], 50.0, h, rho));
        assert!(radius(1.36) < 1.0 && radius(1.38) > 1.0);
        assert!((radius(2.0 / 3.0) - 0.737).abs() < 5e-4 && (radius(4.0 / 3.0) - 0.916).abs() < 5e-4);
        assert!((radius(2.0) - 2.41).abs() < 5e-3);
        for (u, expected) in [(0.25, 33.0), (0.5, 11.4), (0.6, 6.3)] {
            let w = bandwidth_for_inertia_uncertainty(50.0, k, h, u);
            assert!((w - expected).abs() < 0.05 * expected, "u = {u}: {w}");
        }
        let w = bandwidth_for_inertia_uncertainty(50.0, k, h, 0.5);
        assert!((worst_case_decay_rate_per_s(k, w, h, 0.5) - 6.6).abs() < 0.1);
    }

    #[test]
    fn at_1_ms_and_without_uncertainty_the_maximum_is_kept_bit_for_bit() {
        let k1 = [kd(20.0, 0.001); 2];
        for u in [0.0, 0.25, 0.5, 0.6] {
            assert_eq!(bandwidth_for_inertia_uncertainty(50.0, k1, 0.001, u).to_bits(), 50.0_f64.to_bits());
        }
        let k33 = [kd(20.0, 0.033); 2];
        assert_eq!(bandwidth_for_inertia_uncertainty(50.0, k33, 0.033, 0.0).to_bits(), 50.0_f64.to_bits());
    }

    #[test]
    fn more_uncertainty_asks_for_a_slower_observer_and_f32_agrees() {
        let h = 0.033;
        let k = [kd(20.0, h); 2];
        let widths: [f64; 4] =
            [0.2, 0.35, 0.5, 0.6].map(|u| bandwidth_for_inertia_uncertainty(50.0, k, h, u));
        assert!(widths.windows(2).all(|w| w[1] < w[0]), "{widths:?}");
        let k32 = [kd(20.0, h) as f32; 2];
        let w32 = bandwidth_for_inertia_uncertainty(50.0_f32, k32, 0.033_f32, 0.5_f32);
        assert!((f64::from(w32) - widths[2]).abs() < 0.05 * widths[2], "{w32} vs {}", widths[2]);
    }
}
