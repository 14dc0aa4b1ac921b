//! Jackknife protection (docs/reverse.md, §3): the governor is inactive (bit for bit) below its
//! activation angle, its command's derivative is exact, the hitch-angle rate points inward at
//! the limit, and closed loops that jackknife without it keep |ψ| below the limit with it.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use nalgebra::Vector4;
use proptest::prelude::*;
use ttwr_core::dynamic_control::{Controller, ControllerConfig, ControllerKind};
use ttwr_core::flat::{Circle, Line, Trajectory};
use ttwr_core::integrate::{StepTimes, rk4_step};
use ttwr_core::jackknife::JackknifeGuard;
use ttwr_core::kinematic_law::{DomainLimits, KinematicGains, KinematicLaw};
use ttwr_core::kinematics::{Trig, q_dot};
use ttwr_core::model::Model;
use ttwr_core::reference::{Direction, Reference, ReferenceConfig};
use ttwr_core::{Configuration, Error, Velocity};

const D: f64 = 0.17;

fn law() -> KinematicLaw<f64> {
    KinematicLaw::new(KinematicGains::default(), DomainLimits::default(), D).unwrap()
}

fn flats() -> [Trajectory<f64>; 2] {
    [
        Trajectory::Circle(Circle { cx_m: 0.0, cy_m: 0.0, radius_m: 1.0, rate_radps: 0.1, phase_rad: 0.0 }),
        Trajectory::Line(Line { x0_m: 0.0, y0_m: 0.0, vx_mps: 0.1, vy_mps: 0.0 }),
    ]
}

fn reference(flat: &Trajectory<f64>, t: f64, direction: Direction) -> Reference<f64> {
    Reference::at(flat, t, &ReferenceConfig { direction, ..ReferenceConfig::new(D) }).unwrap()
}

/// The (possibly guarded) command at (t, q) for measured u.
fn command(
    flat: &Trajectory<f64>,
    guard: Option<&JackknifeGuard<f64>>,
    t: f64,
    q: &Configuration<f64>,
    u: &Velocity<f64>,
) -> Result<(Velocity<f64>, Velocity<f64>), Error> {
    let out = law().evaluate(&reference(flat, t, Direction::Reverse), q, u)?;
    let out = match guard {
        Some(g) => g.apply(&out, q, &Trig::new(q), u, D),
        None => out,
    };
    Ok((out.u_c, out.du_c))
}

fn state(flat: &Trajectory<f64>, t: f64, (dx, dy, de1, psi): (f64, f64, f64, f64)) -> Configuration<f64> {
    let r = reference(flat, t, Direction::Reverse);
    let th1 = r.th1r + de1;
    Configuration::new(r.xr + dx, r.yr + dy, th1, th1 + psi)
}

/// Max |ψ| of the kinematic closed loop q̇ = S(q)·u_c in reverse (RK4, 10 ms) over `duration_s`
/// and V1 at its end, or the law's error if it gave up.
fn run(
    flat: &Trajectory<f64>,
    guard: Option<&JackknifeGuard<f64>>,
    q0: Configuration<f64>,
    duration_s: f64,
) -> Result<(f64, f64), Error> {
    let m = Model::paper();
    let dt = 0.01;
    let f = |t: f64, q: &Configuration<f64>| -> Result<Configuration<f64>, Error> {
        q_dot(&m, q, &command(flat, guard, t, q, &Velocity::zeros())?.0)
    };
    let mut q = q0;
    let mut worst = (q[3] - q[2]).abs();
    let steps = (duration_s / dt).round() as usize;
    for k in 0..steps {
        let t = k as f64 * dt;
        q = rk4_step(&q, &f(t, &q)?, dt, &StepTimes::new(t, dt), f)?;
        worst = worst.max(ttwr_core::math::wrap_angle(q[3] - q[2]).abs());
    }
    let r = reference(flat, steps as f64 * dt, Direction::Reverse);
    Ok((worst, law().evaluate(&r, &q, &Velocity::zeros())?.v1))
}

#[test]
fn the_guard_keeps_psi_below_the_limit_where_the_bare_law_exceeds_it() {
    let g = JackknifeGuard::default();
    let mut cases = 0;
    for flat in flats() {
        for dy in [-1.0, 0.0, 1.0] {
            for de1 in [-0.6, 0.6] {
                for psi in [-0.85, 0.85] {
                    let q0 = state(&flat, 0.0, (0.0, dy, de1, psi));
                    let (bare, _) = run(&flat, None, q0, 40.0).unwrap();
                    let (guarded, v1_end) = run(&flat, Some(&g), q0, 40.0).unwrap();
                    eprintln!(
                        "e_y {dy:+.1} m, e_th1 {de1:+.1}, psi0 {psi:+.2}: max |psi| bare {bare:.3}, \
                         guarded {guarded:.3} (limit {}), V1(40 s) guarded {v1_end:.2e}",
                        g.limit_psi_rad
                    );
                    assert!(bare > g.limit_psi_rad, "this case would not jackknife without the guard");
                    assert!(guarded < g.limit_psi_rad, "the guard let |psi| reach {guarded}");
                    // Tracking resumes once the hitch is safe.
                    assert!(v1_end < 5e-2, "no convergence after the guard released: V1 = {v1_end}");
                    cases += 1;
                }
            }
        }
    }
    assert_eq!(cases, 24);
}

fn fldc(direction: Direction, guard: Option<JackknifeGuard<f64>>) -> Controller<f64, Trajectory<f64>> {
    Controller::new(ControllerConfig::paper(ControllerKind::Fldc), flats()[0])
        .unwrap()
        .with_direction(direction)
        .with_jackknife_guard(guard)
        .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, rng_seed: proptest::test_runner::RngSeed::Fixed(0x1ac4_4a1f), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn the_guard_is_bit_identical_below_its_activation_angle(
        reverse in proptest::bool::ANY, t in 0.0..60.0f64,
        dx in -0.3..0.3f64, dy in -0.3..0.3f64, de1 in -1.0..1.0f64, psi in -0.6..0.6f64,
        u1 in -0.3..0.3f64, u2 in -1.0..1.0f64,
    ) {
        let direction = if reverse { Direction::Reverse } else { Direction::Forward };
        let r = reference(&flats()[0], t, direction);
        let th1 = r.th1r + de1;
        let q = Configuration::new(r.xr + dx, r.yr + dy, th1, th1 + psi);
        let u = Velocity::new(u1, u2);
        let bare = fldc(direction, None).update(t, &q, &u, &Vector4::zeros());
        let guarded = fldc(direction, Some(JackknifeGuard::default())).update(t, &q, &u, &Vector4::zeros());
        prop_assert_eq!(bare, guarded);
    }

    #[test]
    fn the_guarded_du_c_is_the_derivative_of_the_guarded_u_c(
        which in 0usize..2, t in 0.0..40.0f64,
        dx in -0.2..0.2f64, dy in -0.2..0.2f64, de1 in -0.6..0.6f64,
        abs_psi in 0.55..1.0f64, negative in proptest::bool::ANY,
        u1 in -0.3..0.3f64, u2 in -1.0..1.0f64,
    ) {
        let flat = flats()[which];
        let g = JackknifeGuard::<f64>::default();
        let psi = if negative { -abs_psi } else { abs_psi };
        let q = state(&flat, t, (dx, dy, de1, psi));
        let u = Velocity::new(u1, u2);
        let (_, du) = command(&flat, Some(&g), t, &q, &u).unwrap();
        let qd = q_dot(&Model::paper(), &q, &u).unwrap();
        let fd = support::richardson(
            |s| command(&flat, Some(&g), t + s, &(q + qd * s), &Velocity::zeros()).unwrap().0,
            1e-5 / (1.0 + qd.abs().max()),
        );
        let scale = 1.0 + fd.abs().max();
        prop_assert!((du - fd).abs().max() < 1e-5 * scale, "du_c {} vs fd {}", du, fd);
    }

    #[test]
    fn at_the_limit_the_hitch_angle_rate_points_inward(
        which in 0usize..2, t in 0.0..40.0f64,
        dx in -0.5..0.5f64, dy in -0.5..0.5f64, de1 in -0.8..0.8f64,
        negative in proptest::bool::ANY, over in 0.0..0.3f64,
    ) {
        // Under the guarded command, ψ̇ = u2 − u1·tan ψ/d has the sign of −ψ wherever
        // |ψ| ≥ the limit: the set |ψ| < limit is invariant for the kinematic loop.
        let flat = flats()[which];
        let g = JackknifeGuard::<f64>::default();
        let abs_psi = g.limit_psi_rad + over;
        let psi = if negative { -abs_psi } else { abs_psi };
        let q = state(&flat, t, (dx, dy, de1, psi));
        let cmd = command(&flat, Some(&g), t, &q, &Velocity::zeros());
        prop_assume!(cmd.is_ok());
        let (u, _) = cmd.unwrap();
        let psi_dot = u[1] - u[0] * psi.tan() / D;
        prop_assert!(psi_dot * psi < 0.0, "psi {psi}: psi' {psi_dot}");
        prop_assert!(u[0] >= 0.0, "still reversing at the limit: u1 = {}", u[0]);
    }
}

#[test]
fn invalid_guards_are_refused_naming_the_field() {
    let ok = JackknifeGuard::<f64>::default();
    let cases = [
        (JackknifeGuard { activation_psi_rad: 0.0, ..ok }, "jackknife.activation_psi_rad"),
        (JackknifeGuard { limit_psi_rad: 0.5, ..ok }, "jackknife.limit_psi_rad"),
        (JackknifeGuard { limit_psi_rad: 1.6, ..ok }, "jackknife.limit_psi_rad"),
        (JackknifeGuard { recovery_rate_per_s: f64::NAN, ..ok }, "jackknife.recovery_rate_per_s"),
    ];
    for (g, name) in cases {
        assert_eq!(g.validate(), Err(Error::InvalidParameter { name }));
        let c = Controller::new(ControllerConfig::paper(ControllerKind::Fldc), flats()[0]).unwrap();
        assert_eq!(c.with_jackknife_guard(Some(g)).unwrap_err(), Error::InvalidParameter { name });
    }
}

#[test]
fn f32_agrees_with_f64_on_the_guarded_command() {
    let g64 = JackknifeGuard::<f64>::default();
    let g32 = JackknifeGuard::<f32>::default();
    let law32 = KinematicLaw::<f32>::new(KinematicGains::default(), DomainLimits::default(), 0.17).unwrap();
    let flat32 = Trajectory::Circle(Circle {
        cx_m: 0.0f32,
        cy_m: 0.0,
        radius_m: 1.0,
        rate_radps: 0.1,
        phase_rad: 0.0,
    });
    let cfg32 = ReferenceConfig { direction: Direction::Reverse, ..ReferenceConfig::new(0.17f32) };
    for (t, psi) in [(1.0, 0.65), (7.0, -0.75), (13.0, 0.85), (20.0, -0.95)] {
        let q = state(&flats()[0], t, (0.05, -0.04, 0.2, psi));
        let u = Velocity::new(-0.05, 0.3);
        let (u64c, du64c) = command(&flats()[0], Some(&g64), t, &q, &u).unwrap();
        let q32 = q.map(|v| v as f32);
        let u32v = u.map(|v| v as f32);
        let r32 = Reference::at(&flat32, t as f32, &cfg32).unwrap();
        let out32 =
            g32.apply(&law32.evaluate(&r32, &q32, &u32v).unwrap(), &q32, &Trig::new(&q32), &u32v, 0.17);
        for (a, b) in u64c.iter().chain(du64c.iter()).zip(out32.u_c.iter().chain(out32.du_c.iter())) {
            assert!((f64::from(*b) - a).abs() < 2e-3 * (1.0 + a.abs()), "f32 {b} vs f64 {a} at t = {t}");
        }
    }
}
