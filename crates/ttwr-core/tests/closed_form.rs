//! The closed-form reductions (docs/closed_form.md) against the printed ones: M̄1 = SᵀMS,
//! M̄2 = SᵀMṠ, C̄ = SᵀC(q, S·u) and B̄ = SᵀB of (27)–(28) as matrix products of M, C, B of (26) and
//! S, Ṡ, in both the u-form and the ν-form, over random states, hitch offsets and parameters; and
//! B̄⁻¹ of the u-form in closed form against the inverse of the printed B̄.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::{Matrix2, Matrix4x2, Vector2};
use proptest::prelude::*;
use ttwr_core::dynamics::{Reduced, ReducedNu, coriolis, input_matrix, mass_matrix};
use ttwr_core::kinematics::{Trig, s_dot, s_matrix, s_nu_dot, s_nu_matrix};
use ttwr_core::model::Model;
use ttwr_core::params::VehicleParams;
use ttwr_core::{Configuration, Velocity};

/// The four terms by the printed products, for a given S and Ṡ along q̇ = S·v.
fn by_products(
    m: &Model<f64>,
    q: &Configuration<f64>,
    s: &Matrix4x2<f64>,
    s_dot: &Matrix4x2<f64>,
    v: &Vector2<f64>,
) -> Terms {
    let mm = mass_matrix(m, q);
    let st = s.transpose();
    (st * mm * s, st * mm * s_dot, st * coriolis(m, q, &(s * v)), st * input_matrix(m, q))
}

/// Paper parameters scaled and offset so that every term of (26) is exercised.
fn model(d0: f64, a1: f64, mass_scale: f64, d1: f64) -> Model<f64> {
    let mut p = VehicleParams::paper();
    p.d0_m = d0;
    p.a1_m = a1;
    p.d1_m = d1;
    p.m0_kg *= mass_scale;
    p.m1_kg *= mass_scale;
    Model::new(p).unwrap()
}

fn close(a: &[f64], b: &[f64], scale: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-13 * scale)
}

fn scale_of(terms: &[&[f64]]) -> f64 {
    1.0 + terms.iter().flat_map(|t| t.iter()).fold(0.0f64, |a, v| a.max(v.abs()))
}

type Terms = (Matrix2<f64>, Matrix2<f64>, Vector2<f64>, Matrix2<f64>);

/// The closed form's (M̄1, M̄2, C̄, B̄) against the products', to 1e-13 of their largest entry.
fn agree(closed: Terms, printed: Terms) -> Result<(), TestCaseError> {
    let (m1, m2, c, b) = printed;
    let scale = scale_of(&[m1.as_slice(), m2.as_slice(), c.as_slice(), b.as_slice()]);
    prop_assert!(close(closed.0.as_slice(), m1.as_slice(), scale), "M1 {} vs {}", closed.0, m1);
    prop_assert!(close(closed.1.as_slice(), m2.as_slice(), scale), "M2 {} vs {}", closed.1, m2);
    prop_assert!(close(closed.2.as_slice(), c.as_slice(), scale), "C {} vs {}", closed.2, c);
    prop_assert!(close(closed.3.as_slice(), b.as_slice(), scale), "B {} vs {}", closed.3, b);
    Ok(())
}

fn state() -> impl Strategy<Value = (Configuration<f64>, Vector2<f64>, Model<f64>)> {
    (
        (-3.0..3.0f64, -3.0..3.0f64, -7.0..7.0f64, -1.45..1.45f64),
        (-1.0..1.0f64, -4.0..4.0f64),
        (prop_oneof![Just(0.0), 0.0..0.1f64], prop_oneof![Just(0.0), 0.0..0.1f64], 0.5..3.0f64, 0.1..0.4f64),
    )
        .prop_map(|((x, y, th1, psi), (v1, v2), (d0, a1, k, d1))| {
            (Configuration::new(x, y, th1, th1 + psi), Vector2::new(v1, v2), model(d0, a1, k, d1))
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn u_form_closed_form_is_the_printed_product((q, u, m) in state()) {
        let u: Velocity<f64> = u;
        let r = Reduced::new(&m, &q, &u).unwrap();
        let (m1, m2, c, b) =
            by_products(&m, &q, &s_matrix(&m, &q).unwrap(), &s_dot(&m, &q, &u).unwrap(), &u);
        agree((r.m1bar, r.m2bar, r.cbar, r.bbar), (m1, m2, c, b))?;
    }

    /// B̄⁻¹ in closed form is the inverse of the printed B̄ = SᵀB, any hitch offset, to rounding
    /// relative to its entries (|ψ| < 1.45 keeps sec ψ, and so B̄, within a factor 10 of 1/r).
    #[test]
    fn u_form_closed_form_inverse_inverts_the_printed_input_matrix((q, u, m) in state()) {
        let u: Velocity<f64> = u;
        let r = Reduced::new(&m, &q, &u).unwrap();
        let b = s_matrix(&m, &q).unwrap().transpose() * input_matrix(&m, &q);
        let identity = Matrix2::<f64>::identity();
        let scale = r.bbar_inv.abs().max() * b.abs().max();
        prop_assert!((r.bbar_inv * b - identity).abs().max() <= 1e-14 * scale, "{} · {b}", r.bbar_inv);
        prop_assert!((b * r.bbar_inv - identity).abs().max() <= 1e-14 * scale, "{b} · {}", r.bbar_inv);
        let numeric = b.try_inverse().unwrap();
        prop_assert!((r.bbar_inv - numeric).abs().max() <= 1e-13 * numeric.abs().max());
    }

    #[test]
    fn nu_form_closed_form_is_the_printed_product((q, nu, m) in state()) {
        let t = Trig::new(&q);
        let r = ReducedNu::new(&m, &q, &nu);
        let (m1, m2, c, b) = by_products(&m, &q, &s_nu_matrix(&m, &t), &s_nu_dot(&m, &t, &nu), &nu);
        agree((r.m1bar, r.m2bar, r.cbar, r.bbar), (m1, m2, c, b))?;
    }

    #[test]
    fn closed_forms_agree_in_f32((q, u, m) in state()) {
        // The f32 instantiation (the firmware's) computes the same terms to f32 rounding.
        let p = m.params();
        let p32 = VehicleParams::<f32> {
            m0_kg: p.m0_kg as f32, m1_kg: p.m1_kg as f32, i0_kgm2: p.i0_kgm2 as f32,
            i1_kgm2: p.i1_kgm2 as f32, a0_m: p.a0_m as f32, a1_m: p.a1_m as f32,
            d0_m: p.d0_m as f32, d1_m: p.d1_m as f32, r_m: p.r_m as f32, b_m: p.b_m as f32,
        };
        let m32 = Model::new(p32).unwrap();
        let q32 = q.map(|v| v as f32);
        let r = ReducedNu::new(&m, &q, &u);
        let r32 = ReducedNu::new(&m32, &q32, &u.map(|v| v as f32));
        let scale = scale_of(&[r.m1bar.as_slice(), r.m2bar.as_slice(), r.cbar.as_slice()]);
        for (a, b) in [(r.m1bar, r32.m1bar), (r.m2bar, r32.m2bar), (r.bbar, r32.bbar)] {
            prop_assert!((a - b.map(f64::from)).abs().max() < 1e-4 * scale, "{a} vs {b}");
        }
        prop_assert!((r.cbar - r32.cbar.map(f64::from)).abs().max() < 1e-4 * scale);
    }
}
