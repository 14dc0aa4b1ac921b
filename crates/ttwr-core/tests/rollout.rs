//! The predictions through the one RK4: the plant under a held torque (`hold_over`) and the
//! kinematic model under a velocity law (`roll_out_kinematics`).

use nalgebra::Vector2;
use ttwr_core::closed_loop::{hold_over, hold_step};
use ttwr_core::integrate::StepTimes;
use ttwr_core::kinematics::roll_out_kinematics;
use ttwr_core::model::Model;
use ttwr_core::plant::{NominalPlant, Plant, PlantState};
use ttwr_core::{Configuration, Error, Torque, Velocity};

fn start() -> PlantState<f64> {
    PlantState { q: Configuration::new(0.1, -0.2, 0.3, 0.5), nu: Vector2::new(0.12, 0.2) }
}

#[test]
fn a_hold_over_whole_steps_is_those_steps_bit_for_bit() {
    let plant = NominalPlant { model: Model::<f64>::paper() };
    let tau = Torque::new(0.03, -0.01);
    let h = 0.005;
    let mut x = start();
    for k in 0..7 {
        let t = 2.0 + h * k as f64;
        x = hold_step(&plant, &plant.context(t), &StepTimes::new(t, h), h, &x, &tau).unwrap();
    }
    let held = hold_over(&plant, &start(), &tau, 2.0, 7.0 * h, h).unwrap();
    assert_eq!(held, x);
}

#[test]
fn a_hold_converges_at_fourth_order_and_a_zero_hold_is_the_identity() {
    let plant = NominalPlant { model: Model::<f64>::paper() };
    let tau = Torque::new(0.05, 0.02);
    let at = |step: f64| hold_over(&plant, &start(), &tau, 0.0, 0.4, step).unwrap();
    let fine = at(1e-4);
    let error = |step: f64| (at(step).q - fine.q).abs().max();
    let (coarse, half) = (error(0.1), error(0.05));
    // Halving the step divides the error by about 2⁴ = 16.
    assert!(coarse > 1e-12 && (10.0..24.0).contains(&(coarse / half)), "{coarse:e} {half:e}");
    assert_eq!(hold_over(&plant, &start(), &tau, 1.0, 0.0, 0.005).unwrap(), start());
}

#[test]
fn a_hold_refuses_a_negative_duration_and_a_step_that_is_not_positive() {
    let plant = NominalPlant { model: Model::<f64>::paper() };
    let tau = Torque::zeros();
    let bad = |duration_s: f64, step_s: f64| hold_over(&plant, &start(), &tau, 0.0, duration_s, step_s);
    assert_eq!(bad(-0.1, 0.005), Err(Error::InvalidParameter { name: "duration_s" }));
    assert_eq!(bad(f64::NAN, 0.005), Err(Error::InvalidParameter { name: "duration_s" }));
    assert_eq!(bad(0.1, 0.0), Err(Error::InvalidParameter { name: "max_step_s" }));
    assert_eq!(bad(0.1, f64::INFINITY), Err(Error::InvalidParameter { name: "max_step_s" }));
    assert_eq!(bad(1e6, 1e-9), Err(Error::InvalidParameter { name: "max_step_s" }));
}

#[test]
fn on_the_steady_circle_the_kinematic_rollout_keeps_the_hitch_angle_and_the_radius() {
    // u = (u1, u2) constant with tan ψ = u2·d1/u1: θ1 turns at u2, ψ stays, P1 runs a circle of
    // radius u1/u2 about a fixed centre.
    let model = Model::<f64>::paper();
    let d1 = model.params().d1_m;
    let (u1, u2): (f64, f64) = (0.15, 0.4);
    let psi = (u2 * d1 / u1).atan();
    let q0 = Configuration::new(0.0, 0.0, 0.2, 0.2 + psi);
    let radius = u1 / u2;
    let centre = Vector2::new(-radius * 0.2f64.sin(), radius * 0.2f64.cos());
    let mut worst: f64 = 0.0;
    let end = roll_out_kinematics(
        &model,
        &q0,
        (0.01, 500),
        |_| Velocity::new(u1, u2),
        |k, q| {
            let t = k as f64 * 0.01;
            let off_radius = ((Vector2::new(q[0], q[1]) - centre).norm() - radius).abs();
            worst = worst.max(off_radius).max((q[3] - q[2] - psi).abs()).max((q[2] - 0.2 - u2 * t).abs());
        },
    )
    .unwrap();
    assert!(worst < 1e-9, "{worst:e}");
    assert!((end[2] - (0.2 + u2 * 5.0)).abs() < 1e-9);
}

#[test]
fn a_kinematic_rollout_from_a_jackknife_is_an_error_and_nothing_is_observed() {
    // At ψ = π/2, u1 no longer determines the motion: S(q) is singular.
    let model = Model::<f64>::paper();
    let q0 = Configuration::new(0.0, 0.0, 0.0, core::f64::consts::FRAC_PI_2);
    let mut observed = 0;
    let r = roll_out_kinematics(&model, &q0, (0.01, 10), |_| Velocity::new(0.1, 0.0), |_, _| observed += 1);
    assert_eq!((r, observed), (Err(Error::HitchAngleLimit), 0));
}

#[test]
fn a_kinematic_rollout_stops_at_the_first_non_finite_velocity_and_refuses_a_bad_step() {
    let model = Model::<f64>::paper();
    let q0 = Configuration::new(0.0, 0.0, 0.0, 0.1);
    let (mut calls, mut observed) = (0, 0);
    let law = |t: f64| {
        calls += 1;
        if t > 0.047 { Velocity::new(f64::NAN, 0.0) } else { Velocity::new(0.1, 0.2) }
    };
    let r = roll_out_kinematics(&model, &q0, (0.01, 100), law, |_, _| observed += 1);
    assert_eq!(r, Err(Error::NonFinite { what: "velocity u" }));
    // Steps 1–4 end by t = 0.04; the fifth asks at 0.04, 0.045 twice and 0.05, and stops there.
    assert_eq!((observed, calls), (4, 4 * 4 + 4));
    for h in [0.0, -0.01, f64::NAN] {
        let r = roll_out_kinematics(&model, &q0, (h, 1), |_| Velocity::new(0.1, 0.0), |_, _| ());
        assert_eq!(r, Err(Error::InvalidParameter { name: "h_s" }));
    }
}

#[test]
fn a_hold_takes_the_fewest_equal_steps_and_at_least_one() {
    let plant = NominalPlant { model: Model::<f64>::paper() };
    let tau = Torque::new(0.03, -0.01);
    let steps_of = |duration_s: f64, step_s: f64, steps: u32| {
        let held = hold_over(&plant, &start(), &tau, 0.5, duration_s, step_s).unwrap();
        let h = duration_s / f64::from(steps);
        held == ttwr_core::closed_loop::hold_steps(&plant, &start(), &tau, 0.5, (h, steps)).unwrap()
    };
    // 0.03 / 0.01 divides to 2.9999999999999996 and 0.3 / 0.1 to 2.9999999999999996 too; 0.7 /
    // 0.1 to 6.999999999999999: whole numbers of steps, however the division rounds.
    assert!(steps_of(0.03, 0.01, 3) && steps_of(0.3, 0.1, 3) && steps_of(0.7, 0.1, 7));
    assert!(steps_of(0.035, 0.01, 4) && steps_of(1e-12, 0.01, 1));
}
