//! Judging two final states: exact agreement of the same computation on two machines, and the
//! agreement of the f32 computation with the f64 one.

use crate::{FIELD_COUNT, FIELD_NAMES, FinalState, ReportReal};

/// Distance in units in the last place between two values of the same type: the number of
/// representable values between them (0 iff the bit patterns are equal, or for +0 and −0).
/// Any NaN is `u64::MAX` away from everything but its own bit pattern.
pub fn ulp_distance<T: ReportReal>(a: T, b: T) -> u64 {
    let (ba, bb) = (a.to_bits_u64(), b.to_bits_u64());
    if ba == bb {
        return 0;
    }
    // Unordered iff either side is NaN.
    if a.partial_cmp(&b).is_none() {
        return u64::MAX;
    }
    // Sign-magnitude to a monotonic integer line: −x maps to −|bits(x)|.
    let sign = 1u64 << (T::BITS - 1);
    let line = |bits: u64| -> i128 {
        let magnitude = i128::from(bits & !sign);
        if bits & sign != 0 { -magnitude } else { magnitude }
    };
    u64::try_from((line(ba) - line(bb)).unsigned_abs()).unwrap_or(u64::MAX)
}

/// One field whose bit patterns differ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mismatch<T> {
    /// The field's name (one of [`FIELD_NAMES`]).
    pub field: &'static str,
    /// The value on the first side (the firmware).
    pub left: T,
    /// The value on the second side (the host).
    pub right: T,
    /// Their [`ulp_distance`].
    pub ulps: u64,
}

/// The fields whose bit patterns differ between `left` and `right`, in [`FIELD_NAMES`] order.
/// The step counts are compared separately, with `==`.
pub fn mismatches<T: ReportReal>(
    left: &FinalState<T>,
    right: &FinalState<T>,
) -> impl Iterator<Item = Mismatch<T>> + use<T> {
    mismatches_of(FIELD_NAMES, left.values(), right.values())
}

/// The fields whose bit patterns differ between two value lists of the same loop (`names` in
/// their order): [`mismatches`] for any loop.
pub fn mismatches_of<T: ReportReal, const N: usize>(
    names: [&'static str; N],
    left: [T; N],
    right: [T; N],
) -> impl Iterator<Item = Mismatch<T>> + use<T, N> {
    names.into_iter().zip(left).zip(right).filter_map(|((field, l), r)| {
        let ulps = ulp_distance(l, r);
        (l.to_bits_u64() != r.to_bits_u64()).then_some(Mismatch { field, left: l, right: r, ulps })
    })
}

/// The bound on |x_f32 − x_f64| for one field: `abs + rel·|x_f64|`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Absolute part, in the field's unit.
    pub abs: f64,
    /// Relative part.
    pub rel: f64,
}

/// The f32-vs-f64 bounds of the paper-ideal run, per field in [`FIELD_NAMES`] order.
///
/// Why these sizes: f32 carries 24 bits (unit round-off u ≈ 6·10⁻⁸). The state q, ν is
/// pulled back to the reference by the feedback every period, so its rounding does not grow
/// with the run: measured |f32 − f64| is at most 3·10⁻⁶ (m, rad, m/s, rad/s), and the bounds
/// allow about ten times that. γ̂ is a running sum of 3000 Euler increments rounded in f32,
/// whose error can grow like 3000·u ≈ 2·10⁻⁴ of its value; measured 7·10⁻⁵, bound 5·10⁻⁴. τ
/// is small at the end (10⁻³ N·m), so its bound is absolute. The measured values are in
/// docs/embedded.md. A run one period short already breaks nine of the bounds (test
/// `a_wrong_computation_fails_the_f32_vs_f64_bounds`).
pub const F32_VS_F64: [Tolerance; FIELD_COUNT] = [
    Tolerance { abs: 0.0, rel: 1e-6 }, // t [s]: k·Ts, one rounding
    Tolerance { abs: 1e-5, rel: 0.0 }, // x [m]
    Tolerance { abs: 1e-5, rel: 0.0 }, // y [m]
    Tolerance { abs: 1e-5, rel: 0.0 }, // θ1 [rad]
    Tolerance { abs: 3e-5, rel: 0.0 }, // θ0 [rad]
    Tolerance { abs: 5e-6, rel: 0.0 }, // v0 [m/s]
    Tolerance { abs: 3e-5, rel: 0.0 }, // ω0 [rad/s]
    Tolerance { abs: 5e-6, rel: 0.0 }, // u1 [m/s]
    Tolerance { abs: 3e-5, rel: 0.0 }, // u2 [rad/s]
    Tolerance { abs: 0.0, rel: 5e-4 }, // γ̂0
    Tolerance { abs: 0.0, rel: 5e-4 }, // γ̂1
    Tolerance { abs: 0.0, rel: 5e-4 }, // γ̂2
    Tolerance { abs: 0.0, rel: 5e-4 }, // γ̂3
    Tolerance { abs: 3e-5, rel: 0.0 }, // τ_r [N·m]
    Tolerance { abs: 3e-5, rel: 0.0 }, // τ_l [N·m]
    Tolerance { abs: 1e-5, rel: 0.0 }, // e_pos [m]
];

/// The f32-vs-f64 bounds of the robust paper-case1 run, per field in
/// [`crate::robust::ROBUST_FIELD_NAMES`] order.
///
/// Why these sizes: as in paper-ideal, the feedback pulls q and ν back to the reference every
/// sample, and the observer's δ̂ follows the (same) plant, so the rounding of f32 does not grow
/// over the 1,515 samples. Measured |f32 − f64| at 49.995 s: at most 7·10⁻⁶ in q and ν (θ0 and
/// ω0 the largest), 3·10⁻⁷ in δ̂, 2·10⁻⁶ in δ̂̇, 4·10⁻⁷ in τ, 2·10⁻⁶ in e_pos; the bounds are
/// about ten times that. t is k·dt, one rounding: relative. The supervisor's mode and the
/// counts of reshaped and recovering samples must be equal (abs 0): a different count would mean
/// that f32 took a different branch. The measured values are in docs/embedded.md. A run one
/// sample short breaks 14 of the 18 bounds, all but δ̂̇_l and the three counts (test
/// `robust::tests::a_wrong_computation_fails_the_robust_bounds`).
pub const ROBUST_F32_VS_F64: [Tolerance; crate::robust::ROBUST_FIELD_COUNT] = [
    Tolerance { abs: 0.0, rel: 1e-6 }, // t [s]: j·dt, one rounding
    Tolerance { abs: 2e-5, rel: 0.0 }, // x [m]
    Tolerance { abs: 2e-5, rel: 0.0 }, // y [m]
    Tolerance { abs: 1e-5, rel: 0.0 }, // θ1 [rad]
    Tolerance { abs: 1e-4, rel: 0.0 }, // θ0 [rad]
    Tolerance { abs: 5e-6, rel: 0.0 }, // v0 [m/s]
    Tolerance { abs: 5e-5, rel: 0.0 }, // ω0 [rad/s]
    Tolerance { abs: 5e-6, rel: 0.0 }, // δ̂_r [N·m]
    Tolerance { abs: 5e-6, rel: 0.0 }, // δ̂_l [N·m]
    Tolerance { abs: 3e-5, rel: 0.0 }, // δ̂̇_r [N·m/s]
    Tolerance { abs: 3e-5, rel: 0.0 }, // δ̂̇_l [N·m/s]
    Tolerance { abs: 5e-6, rel: 0.0 }, // τ_r [N·m]
    Tolerance { abs: 5e-6, rel: 0.0 }, // τ_l [N·m]
    Tolerance { abs: 2e-5, rel: 0.0 }, // e_pos [m]
    Tolerance { abs: 1e-6, rel: 0.0 }, // e_θ1 [rad]
    Tolerance { abs: 0.0, rel: 0.0 },  // mode
    Tolerance { abs: 0.0, rel: 0.0 },  // samples reshaped by the allocation
    Tolerance { abs: 0.0, rel: 0.0 },  // samples in recovery
];

/// One field of the f32-vs-f64 comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deviation {
    /// The field's name.
    pub field: &'static str,
    /// The f32 value (exactly widened).
    pub single: f64,
    /// The f64 value.
    pub double: f64,
    /// |single − double|.
    pub abs: f64,
    /// The allowed bound for this field.
    pub bound: f64,
}

impl Deviation {
    /// Whether the deviation is within its bound (false for a NaN on either side).
    pub fn ok(&self) -> bool {
        self.abs <= self.bound
    }
}

/// The f32-vs-f64 deviation of every field against `tolerance`.
pub fn f32_vs_f64(
    single: &FinalState<f32>,
    double: &FinalState<f64>,
    tolerance: &[Tolerance; FIELD_COUNT],
) -> [Deviation; FIELD_COUNT] {
    f32_vs_f64_of(&FIELD_NAMES, &single.values(), &double.values(), tolerance)
}

/// [`f32_vs_f64`] for any loop's value lists (`names` in their order).
pub fn f32_vs_f64_of<const N: usize>(
    names: &[&'static str; N],
    single: &[f32; N],
    double: &[f64; N],
    tolerance: &[Tolerance; N],
) -> [Deviation; N] {
    let (s, d) = (single, double);
    core::array::from_fn(|i| {
        let (a, b) = (f64::from(s[i]), d[i]);
        let t = tolerance[i];
        Deviation {
            field: names[i],
            single: a,
            double: b,
            abs: (a - b).abs(),
            bound: t.abs + t.rel * b.abs(),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::{StateLine, parse_state};
    use crate::{IdealLoopScenario, run};
    use std::string::ToString;
    use std::vec::Vec;

    #[test]
    fn ulp_distance_counts_representable_values() {
        assert_eq!(ulp_distance(1.0_f32, 1.0), 0);
        assert_eq!(ulp_distance(0.0_f32, -0.0), 0);
        assert_eq!(ulp_distance(1.0_f32, f32::from_bits(1.0_f32.to_bits() + 3)), 3);
        assert_eq!(ulp_distance(f32::from_bits(1), -f32::from_bits(1)), 2);
        assert_eq!(ulp_distance(-1.0_f64, f64::from_bits((-1.0_f64).to_bits() + 1)), 1);
        assert_eq!(ulp_distance(f64::NAN, 1.0), u64::MAX);
    }

    #[test]
    fn a_one_ulp_perturbation_is_caught_in_every_field() {
        let state = run(&IdealLoopScenario::<f32>::paper_ideal()).unwrap();
        for i in 0..FIELD_COUNT {
            let mut values = state.values();
            values[i] = f32::from_bits(values[i].to_bits() ^ 1);
            let perturbed = FinalState::from_values(state.steps, &values);
            // Through the text, as the firmware's output reaches the host.
            let read = parse_state::<f32>(&StateLine(&perturbed).to_string()).unwrap();
            let found: Vec<_> = mismatches(&read, &state).collect();
            assert_eq!(found.len(), 1, "field {}", FIELD_NAMES[i]);
            assert_eq!((found[0].field, found[0].ulps), (FIELD_NAMES[i], 1));
        }
    }

    #[test]
    fn f32_agrees_with_f64_within_the_bounds() {
        let single = run(&IdealLoopScenario::<f32>::paper_ideal()).unwrap();
        let double = run(&IdealLoopScenario::<f64>::paper_ideal()).unwrap();
        let dev = f32_vs_f64(&single, &double, &F32_VS_F64);
        for d in &dev {
            assert!(d.ok(), "{d:?}");
        }
        // The comparison is not vacuous: f32 does differ from f64.
        assert!(dev.iter().any(|d| d.abs > 0.0));
    }

    #[test]
    fn a_wrong_computation_fails_the_f32_vs_f64_bounds() {
        // One period fewer is the kind of slip (an off-by-one in the loop) the bounds must see:
        // it moves t, q, ν and u (γ̂ and τ change by less than f32's own rounding).
        let mut scenario = IdealLoopScenario::<f32>::paper_ideal();
        scenario.control_steps -= 1;
        let short = run(&scenario).unwrap();
        let double = run(&IdealLoopScenario::<f64>::paper_ideal()).unwrap();
        let failing = f32_vs_f64(&short, &double, &F32_VS_F64).iter().filter(|d| !d.ok()).count();
        assert!(failing >= 9, "{failing}");
    }
}
