//! The state estimator (docs/estimator.md): its prediction against the model, convergence on
//! the exact model, delayed fusion, the gate, the disturbance step, blindness, encoders, angle
//! wrap, f32 against f64, and its configuration's validation.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ttwr_core::closed_loop::hold_step;
use ttwr_core::estimator::filter::{
    Covariance, DELTA_L, DELTA_R, Filter, HITCH_OFFSET, OMEGA0, ProcessNoise, STATES, StateVector, THETA0,
    V0, jacobian, rate,
};
use ttwr_core::estimator::{CameraOutcome, CameraPose, Estimator, EstimatorConfig, EstimatorStatus};
use ttwr_core::integrate::StepTimes;
use ttwr_core::kinematics::Trig;
use ttwr_core::model::Model;
use ttwr_core::plant::{Plant, PlantRates, PlantState, rates_nu};
use ttwr_core::{Configuration, Error, Torque};

/// The paper's model with a constant torque-level disturbance.
struct Disturbed {
    model: Model<f64>,
    d: Torque<f64>,
}

impl Plant<f64> for Disturbed {
    type Context<'a> = &'a Model<f64>;
    fn context(&self, _t_s: f64) -> &Model<f64> {
        &self.model
    }
    fn model<'c>(&self, ctx: &'c &Model<f64>) -> &'c Model<f64> {
        ctx
    }
    fn saturate(&self, tau: &Torque<f64>) -> (Torque<f64>, [bool; 2]) {
        (*tau, [false; 2])
    }
    fn rates(
        &self,
        _ctx: &&Model<f64>,
        _t_s: f64,
        state: &PlantState<f64>,
        trig: &Trig<f64>,
        tau: &Torque<f64>,
    ) -> Result<PlantRates<f64>, Error> {
        rates_nu(&self.model, trig, state, tau, &self.d)
    }
}

const DT: f64 = 0.001;

/// A torque that makes the robot drive and turn: a mean push and a slow differential wobble.
fn torque_at(t: f64) -> Torque<f64> {
    Torque::new(0.02 + 0.01 * (1.3 * t).sin(), 0.02 - 0.01 * (1.3 * t).sin())
}

/// The truth: the plant run at 1 ms with the torque held over each 33 ms period.
fn truth(plant: &Disturbed, periods: usize, period_steps: usize) -> Vec<PlantState<f64>> {
    let mut x = PlantState { q: Configuration::new(0.1, 0.2, 0.3, 0.5), nu: nalgebra::Vector2::zeros() };
    let mut out = vec![x];
    for k in 0..periods * period_steps {
        let t = k as f64 * DT;
        let tau = torque_at((k / period_steps * period_steps) as f64 * DT);
        x = hold_step(plant, &plant.context(t), &StepTimes::new(t, DT), DT, &x, &tau).expect("plant step");
        out.push(x);
    }
    out
}

/// Deterministic pseudo-noise in [-1, 1] (a fixed sequence, so that failures reproduce).
fn wobble(i: usize) -> f64 {
    ((i as f64 * 12.9898).sin() * 43_758.545_3).fract() * 2.0 - 1.0
}

#[test]
fn covariance_step_matches_the_derivative_of_the_rk4_prediction() {
    // The filter's P ← F·P·Fᵀ over one substep equals J·P·Jᵀ with J the Jacobian of its own RK4
    // prediction (central differences) to O(h³): the error is small and falls at least
    // sevenfold when h halves.
    let model = Model::<f64>::paper();
    let mut x = StateVector::zeros();
    for (i, v) in [0.1, 0.2, 0.4, 0.9, 0.05, 0.3, 0.01, -0.02, 0.003, 0.001, 0.0, 0.0, 0.0].iter().enumerate()
    {
        x[i] = *v;
    }
    let tau = Torque::new(0.05, -0.03);
    let p0 = Covariance::from_diagonal(&StateVector::from_fn(|i, _| 1e-4 * (1.0 + i as f64)));
    let error_at = |h: f64| {
        let filter = |x0: &StateVector<f64>| {
            let mut f = Filter { t_s: 0.0, x: *x0, p: p0, tau, next_event: 0, encoder_base: None };
            f.predict(&model, &ProcessNoise { density: StateVector::zeros() }, h, h).expect("predict");
            f
        };
        let eps = 1e-6;
        let mut j = Covariance::zeros();
        for c in 0..STATES {
            let mut plus = x;
            let mut minus = x;
            plus[c] += eps;
            minus[c] -= eps;
            j.set_column(c, &((filter(&plus).x - filter(&minus).x) / (2.0 * eps)));
        }
        let expected = j * p0 * j.transpose();
        let got = filter(&x).p;
        (got - expected).norm()
    };
    // Measured: 4.4e-6 at 10 ms, 3.0e-7 at 5 ms (‖P0‖ = 8.4e-4); A at the substep's start
    // instead of its midpoint gives a ratio of 4 (second order).
    let (coarse, fine) = (error_at(0.01), error_at(0.005));
    assert!(fine < 1e-3 * p0.norm(), "error {fine} at 5 ms against |P0| = {}", p0.norm());
    let ratio = coarse / fine;
    assert!(ratio > 7.0, "error ratio {ratio} ({coarse} / {fine}): not third order");
}

#[test]
fn jacobian_columns_agree_with_a_finer_difference() {
    let model = Model::<f64>::paper();
    let mut x = StateVector::zeros();
    x[2] = 0.7;
    x[3] = 1.2;
    x[V0] = 0.08;
    x[OMEGA0] = -0.4;
    x[DELTA_R] = 0.1;
    x[HITCH_OFFSET] = 0.03;
    let tau = Torque::new(0.2, 0.1);
    let a = jacobian(&model, &x, &tau).expect("jacobian");
    for j in 0..STATES {
        let h = 1e-7;
        let mut plus = x;
        plus[j] += h;
        let column = (rate(&model, &plus, &tau).expect("rate") - rate(&model, &x, &tau).expect("rate")) / h;
        for i in 0..STATES {
            assert!((column[i] - a[(i, j)]).abs() < 1e-5 * (1.0 + column[i].abs()), "A[{i},{j}]");
        }
    }
}

/// Runs an estimator over a truth with camera frames every `period_steps`, captured at the
/// period's start and arriving `latency_periods` later; returns the estimates at each period.
fn run_estimator(
    config: EstimatorConfig<f64>,
    states: &[PlantState<f64>],
    period_steps: usize,
    latency_periods: usize,
    noise: (f64, f64),
) -> Vec<ttwr_core::estimator::Estimate<f64>> {
    let mut est: Estimator<f64, 64> = Estimator::new(config).expect("config");
    let periods = (states.len() - 1) / period_steps;
    let mut out = Vec::new();
    for k in 0..periods {
        let t = (k * period_steps) as f64 * DT;
        if k >= latency_periods {
            let c = k - latency_periods;
            let x = &states[c * period_steps];
            let i = 4 * c;
            let q = Configuration::new(
                x.q[0] + noise.0 * wobble(i),
                x.q[1] + noise.0 * wobble(i + 1),
                x.q[2] + noise.1 * wobble(i + 2),
                x.q[3] + noise.1 * wobble(i + 3),
            );
            est.fuse_camera(&CameraPose { capture_s: (c * period_steps) as f64 * DT, q }).expect("fuse");
        }
        if let Some(e) = est.estimate_at(t).expect("estimate") {
            out.push(e);
        }
        est.apply_torque(t, &torque_at(t)).expect("torque");
    }
    out
}

#[test]
fn estimates_converge_to_the_true_velocity_and_disturbance_on_the_exact_model() {
    let plant = Disturbed { model: Model::paper(), d: Torque::new(0.03, -0.02) };
    let states = truth(&plant, 300, 33);
    let config = EstimatorConfig::paper(5e-4, 2e-3);
    let estimates = run_estimator(config, &states, 33, 0, (1e-4, 5e-4));
    let last = estimates.last().expect("estimates");
    let x = &states[299 * 33];
    assert!((last.nu[0] - x.nu[0]).abs() < 3e-3, "v0 {} vs {}", last.nu[0], x.nu[0]);
    assert!((last.nu[1] - x.nu[1]).abs() < 3e-2, "omega0 {} vs {}", last.nu[1], x.nu[1]);
    assert!((last.disturbance_nm[0] - 0.03).abs() < 3e-3, "delta_r {}", last.disturbance_nm[0]);
    assert!((last.disturbance_nm[1] + 0.02).abs() < 3e-3, "delta_l {}", last.disturbance_nm[1]);
    assert!((last.q[0] - x.q[0]).abs() < 5e-4 && (last.q[1] - x.q[1]).abs() < 5e-4);
    assert!(last.hitch_offset_m.abs() < 2e-3, "d0 {}", last.hitch_offset_m);
    assert_eq!(last.status, EstimatorStatus::Tracking);
}

#[test]
fn a_late_frame_fused_at_its_capture_time_gives_the_in_order_estimate() {
    // Latency of two periods: the frame of t_c is fused when it arrives, against the filter of
    // t_c, and the torques since are re-applied. The same frames fused at once must give the
    // same estimate of the same instant.
    let plant = Disturbed { model: Model::paper(), d: Torque::new(0.01, 0.0) };
    let states = truth(&plant, 60, 33);
    let config = EstimatorConfig::paper(5e-4, 2e-3);
    let mut late: Estimator<f64, 64> = Estimator::new(config).expect("config");
    let mut now: Estimator<f64, 64> = Estimator::new(config).expect("config");
    let pose = |k: usize| CameraPose { capture_s: (k * 33) as f64 * DT, q: states[k * 33].q };
    for k in 0..58 {
        let t = (k * 33) as f64 * DT;
        now.fuse_camera(&pose(k)).expect("fuse");
        if k >= 2 {
            late.fuse_camera(&pose(k - 2)).expect("fuse");
        }
        late.estimate_at(t).expect("estimate");
        now.estimate_at(t).expect("estimate");
        late.apply_torque(t, &torque_at(t)).expect("torque");
        now.apply_torque(t, &torque_at(t)).expect("torque");
    }
    // After the last two frames arrive, both have fused the same frames.
    let t_end = (57 * 33) as f64 * DT;
    late.fuse_camera(&pose(56)).expect("fuse");
    late.fuse_camera(&pose(57)).expect("fuse");
    let a = late.estimate_at(t_end + 0.01).expect("estimate").expect("some");
    let b = now.estimate_at(t_end + 0.01).expect("estimate").expect("some");
    for i in 0..4 {
        assert!((a.q[i] - b.q[i]).abs() < 1e-9, "q[{i}] {} vs {}", a.q[i], b.q[i]);
    }
    assert!((a.nu - b.nu).norm() < 1e-9 && (a.disturbance_nm - b.disturbance_nm).norm() < 1e-9);
    assert!((a.covariance - b.covariance).norm() < 1e-9 * b.covariance.norm());
}

#[test]
fn a_pose_that_jumps_is_gated_and_a_torque_step_is_not() {
    let model = Model::paper();
    let config = EstimatorConfig::paper(5e-4, 2e-3);
    // A true torque step of 0.5 N·m at t = 1 s.
    let calm = Disturbed { model, d: Torque::zeros() };
    let states = truth(&calm, 31, 33);
    let stepped = Disturbed { model, d: Torque::new(0.5, -0.5) };
    let mut est: Estimator<f64, 64> = Estimator::new(config).expect("config");
    let mut x = *states.last().expect("states");
    for k in 0..=31 {
        let t = (k * 33) as f64 * DT;
        est.fuse_camera(&CameraPose { capture_s: t, q: states[k * 33].q }).expect("fuse");
        est.estimate_at(t).expect("estimate");
        est.apply_torque(t, &torque_at(t)).expect("torque");
    }
    // The step acts from the frame at t0 on; the next frame is explained by the step.
    let t0 = (31 * 33) as f64 * DT;
    for j in 0..33 {
        let t = t0 + j as f64 * DT;
        x = hold_step(&stepped, &stepped.context(t), &StepTimes::new(t, DT), DT, &x, &torque_at(t0))
            .expect("step");
    }
    let t1 = t0 + 0.033;
    let outcome = est.fuse_camera(&CameraPose { capture_s: t1, q: x.q }).expect("fuse");
    assert!(matches!(outcome, CameraOutcome::Fused(_)), "{outcome:?}");
    assert_eq!(est.counts().disturbance_steps, 1);
    let e = est.estimate_at(t1).expect("estimate").expect("some");
    assert!(
        (e.disturbance_nm[0] - 0.5).abs() < 0.1 && (e.disturbance_nm[1] + 0.5).abs() < 0.1,
        "{:?}",
        e.disturbance_nm
    );
    // A pose 10 cm beside the prediction: no disturbance within 1 N·m explains it.
    let mut jumped = x.q;
    jumped[1] += 0.1;
    let outcome = est.fuse_camera(&CameraPose { capture_s: t1 + 0.033, q: jumped }).expect("fuse");
    assert!(matches!(outcome, CameraOutcome::Gated(d2) if d2 > 18.0), "{outcome:?}");
    assert_eq!(est.counts().poses_gated, 1);
}

#[test]
fn without_frames_the_covariance_grows_and_the_estimator_goes_blind() {
    let config = EstimatorConfig::paper(5e-4, 2e-3);
    let mut est: Estimator<f64, 64> = Estimator::new(config).expect("config");
    assert_eq!(est.estimate_at(0.0).expect("estimate"), None);
    est.fuse_camera(&CameraPose { capture_s: 0.0, q: Configuration::new(0.0, 0.0, 0.0, 0.0) }).expect("fuse");
    let mut last_var = 0.0;
    for k in 0..40 {
        let t = k as f64 * 0.033;
        let e = est.estimate_at(t).expect("estimate").expect("some");
        let var = e.covariance[(0, 0)] + e.covariance[(1, 1)];
        assert!(var >= last_var, "position variance fell at {t}");
        last_var = var;
        let expected =
            if t > config.blind_after_s { EstimatorStatus::Blind } else { EstimatorStatus::Tracking };
        assert_eq!(e.status, expected, "at {t}");
        est.apply_torque(t, &Torque::new(0.01, 0.01)).expect("torque");
    }
}

#[test]
fn headings_that_cross_pi_are_fused_continuously() {
    // The robot spins up on the spot from rest at θ = 3 rad and turns through θ = π; the camera
    // reports wrapped angles, the estimate counts turns. Every pose after the first is fused as
    // it is: no gate, no step fit, no re-acquisition.
    let plant = Disturbed { model: Model::paper(), d: Torque::zeros() };
    let mut x = PlantState { q: Configuration::new(0.0, 0.0, 3.0, 3.0), nu: nalgebra::Vector2::zeros() };
    let config = EstimatorConfig::paper(5e-4, 2e-3);
    let mut est: Estimator<f64, 64> = Estimator::new(config).expect("config");
    let wrap = |a: f64| ttwr_core::math::wrap_angle(a);
    let tau = Torque::new(0.004, -0.004);
    for k in 0..90 {
        let t = k as f64 * 0.033;
        let q = Configuration::new(x.q[0], x.q[1], wrap(x.q[2]), wrap(x.q[3]));
        let outcome = est.fuse_camera(&CameraPose { capture_s: t, q }).expect("fuse");
        assert!(
            matches!(outcome, CameraOutcome::Initialized | CameraOutcome::Fused(_)),
            "at {t}: {outcome:?}"
        );
        est.estimate_at(t).expect("estimate");
        est.apply_torque(t, &tau).expect("torque");
        for j in 0..33 {
            let s = t + j as f64 * DT;
            x = hold_step(&plant, &plant.context(s), &StepTimes::new(s, DT), DT, &x, &tau).expect("step");
        }
    }
    let c = est.counts();
    assert_eq!((c.poses_gated, c.disturbance_steps, c.reacquisitions), (0, 0, 0), "{c:?}");
    let e = est.estimate_at(90.0 * 0.033).expect("estimate").expect("some");
    assert!(x.q[3] > 3.5, "the robot must have turned past pi: {}", x.q[3]);
    assert!((e.q[3] - x.q[3]).abs() < 0.01, "theta0 {} vs {}", e.q[3], x.q[3]);
}

#[test]
fn after_a_lockout_the_filter_restarts_at_the_pose() {
    let config = EstimatorConfig::paper(5e-4, 2e-3);
    let mut est: Estimator<f64, 64> = Estimator::new(config).expect("config");
    est.fuse_camera(&CameraPose { capture_s: 0.0, q: Configuration::zeros() }).expect("fuse");
    // Three poses 2 m away (no torque within the bound explains that in 0.1 s): two are gated,
    // the third restarts the filter there.
    let far = Configuration::new(2.0, 0.0, 0.0, 0.0);
    for k in 1..=3 {
        let t = k as f64 * 0.033;
        est.apply_torque(t - 0.033, &Torque::zeros()).expect("torque");
        let outcome = est.fuse_camera(&CameraPose { capture_s: t, q: far }).expect("fuse");
        if k < 3 {
            assert!(matches!(outcome, CameraOutcome::Gated(_)), "{k}: {outcome:?}");
        } else {
            assert!(matches!(outcome, CameraOutcome::Fused(_)), "{k}: {outcome:?}");
        }
    }
    let c = est.counts();
    assert_eq!((c.poses_gated, c.reacquisitions), (2, 1), "{c:?}");
    let e = est.estimate_at(0.1).expect("estimate").expect("some");
    assert!((e.q[0] - 2.0).abs() < 1e-6, "x {}", e.q[0]);
    assert!(e.std[V0] > 0.1 && e.std[DELTA_R] > 0.5, "re-acquired spreads {:?}", e.std);
}

#[test]
fn encoders_reveal_a_torque_step_before_the_next_frame() {
    // A ±0.3 N·m step right after a frame; encoders read every millisecond, the next frame 33 ms
    // later. With the encoders' step test the disturbance is estimated within 15 ms; without it
    // (its threshold out of reach) the filter reads the counts as a velocity change and is far
    // off.
    let model = Model::paper();
    let calm = Disturbed { model, d: Torque::zeros() };
    let states = truth(&calm, 30, 33);
    let stepped = Disturbed { model, d: Torque::new(0.3, -0.3) };
    let quantum = std::f64::consts::TAU / 1024.0;
    let mut errors = Vec::new();
    for threshold in [13.82, 1e30] {
        let mut config = EstimatorConfig::paper(5e-4, 2e-3);
        config.encoder_counts_per_rev = Some(1024);
        config.encoder_step_chi2 = threshold;
        let mut est: Estimator<f64, 256> = Estimator::new(config).expect("config");
        let mut wheel = [0.0f64; 2];
        let mut x = states[0];
        let mut t = 0.0;
        let mut estimate = None;
        for k in 0..(30 * 33 + 15) {
            t = k as f64 * DT;
            if k % 33 == 0 && k <= 30 * 33 {
                est.fuse_camera(&CameraPose { capture_s: t, q: x.q }).expect("fuse");
            }
            est.read_encoders(t, wheel.map(|a| (a / quantum).floor() as i64)).expect("encoders");
            estimate = est.estimate_at(t).expect("estimate");
            let tau = torque_at((k / 33 * 33) as f64 * DT);
            if k % 33 == 0 {
                est.apply_torque(t, &tau).expect("torque");
            }
            let plant = if k >= 30 * 33 { &stepped } else { &calm };
            let next =
                hold_step(plant, &plant.context(t), &StepTimes::new(t, DT), DT, &x, &tau).expect("step");
            let (a, b) = (
                ttwr_core::kinematics::wheel_rates_from_nu(&model, &x.nu),
                ttwr_core::kinematics::wheel_rates_from_nu(&model, &next.nu),
            );
            for w in 0..2 {
                wheel[w] += 0.5 * DT * (a[w] + b[w]);
            }
            x = next;
        }
        let e = estimate.expect("some");
        errors.push((e.disturbance_nm - Torque::new(0.3, -0.3)).norm());
        let _ = t;
    }
    assert!(errors[0] < 0.1, "with the step test: {}", errors[0]);
    assert!(errors[1] > 2.0 * errors[0], "the step test must matter: {errors:?}");
}

#[test]
fn encoders_sharpen_the_velocity_estimate() {
    let plant = Disturbed { model: Model::paper(), d: Torque::zeros() };
    let states = truth(&plant, 200, 33);
    let quantum = std::f64::consts::TAU / 1024.0;
    let mut errors = [0.0; 2];
    for (slot, counts) in [None, Some(1024)].into_iter().enumerate() {
        let mut config = EstimatorConfig::paper(5e-4, 2e-3);
        config.encoder_counts_per_rev = counts;
        let mut est: Estimator<f64, 64> = Estimator::new(config).expect("config");
        let mut wheel = [0.0f64; 2];
        let model = Model::<f64>::paper();
        for k in 0..200 {
            let t = (k * 33) as f64 * DT;
            let i = 4 * k;
            let x = &states[k * 33];
            let q = Configuration::new(
                x.q[0] + 5e-4 * wobble(i),
                x.q[1] + 5e-4 * wobble(i + 1),
                x.q[2] + 2e-3 * wobble(i + 2),
                x.q[3] + 2e-3 * wobble(i + 3),
            );
            est.fuse_camera(&CameraPose { capture_s: t, q }).expect("fuse");
            if k > 0 {
                // The wheel angle by the trapezoidal rule over the 1 ms truth.
                for s in (k - 1) * 33..k * 33 {
                    let a = ttwr_core::kinematics::wheel_rates_from_nu(&model, &states[s].nu);
                    let b = ttwr_core::kinematics::wheel_rates_from_nu(&model, &states[s + 1].nu);
                    for w in 0..2 {
                        wheel[w] += 0.5 * DT * (a[w] + b[w]);
                    }
                }
            }
            est.read_encoders(t, wheel.map(|a| (a / quantum).floor() as i64)).expect("encoders");
            let e = est.estimate_at(t).expect("estimate").expect("some");
            if k >= 100 {
                errors[slot] += (e.nu[0] - x.nu[0]).powi(2) + (0.1 * (e.nu[1] - x.nu[1])).powi(2);
            }
            est.apply_torque(t, &torque_at(t)).expect("torque");
        }
    }
    assert!(errors[1] < 0.25 * errors[0], "with encoders {} against {} without", errors[1], errors[0]);
}

#[test]
fn single_precision_follows_double_precision() {
    let plant = Disturbed { model: Model::paper(), d: Torque::new(0.02, 0.01) };
    let states = truth(&plant, 120, 33);
    let e64 = run_estimator(EstimatorConfig::paper(5e-4, 2e-3), &states, 33, 1, (2e-4, 1e-3));
    let mut est: Estimator<f32, 64> = Estimator::new(EstimatorConfig::paper(5e-4f32, 2e-3)).expect("config");
    let mut last = None;
    for k in 0..120 {
        let t = (k * 33) as f64 * DT;
        if k >= 1 {
            let c = k - 1;
            let x = &states[c * 33];
            let i = 4 * c;
            let q = Configuration::new(
                (x.q[0] + 2e-4 * wobble(i)) as f32,
                (x.q[1] + 2e-4 * wobble(i + 1)) as f32,
                (x.q[2] + 1e-3 * wobble(i + 2)) as f32,
                (x.q[3] + 1e-3 * wobble(i + 3)) as f32,
            );
            est.fuse_camera(&CameraPose { capture_s: (c * 33) as f32 * 0.001, q }).expect("fuse");
        }
        last = est.estimate_at(t as f32).expect("estimate");
        let tau = torque_at(t);
        est.apply_torque(t as f32, &Torque::new(tau[0] as f32, tau[1] as f32)).expect("torque");
    }
    let a = last.expect("some");
    let b = e64.last().expect("some");
    assert!((f64::from(a.q[0]) - b.q[0]).abs() < 1e-4 && (f64::from(a.q[1]) - b.q[1]).abs() < 1e-4);
    assert!((f64::from(a.nu[0]) - b.nu[0]).abs() < 2e-3, "{} vs {}", a.nu[0], b.nu[0]);
    assert!((f64::from(a.disturbance_nm[0]) - b.disturbance_nm[0]).abs() < 5e-3);
}

#[test]
fn a_full_history_predicts_the_delayed_filter_forward_and_old_frames_are_refused() {
    let config = EstimatorConfig::paper(5e-4, 2e-3);
    let mut est: Estimator<f64, 4> = Estimator::new(config).expect("config");
    est.fuse_camera(&CameraPose { capture_s: 0.0, q: Configuration::zeros() }).expect("fuse");
    for k in 0..10 {
        est.apply_torque(k as f64 * 0.01, &Torque::new(0.01, 0.01)).expect("torque");
    }
    assert_eq!(est.counts().history_overflows, 6);
    // The delayed filter predicted over the six events pushed out and stands at 0.05 s: a frame
    // of 0.03 s is too old, one of 0.07 s is fused.
    let outcome = est.fuse_camera(&CameraPose { capture_s: 0.03, q: Configuration::zeros() }).expect("fuse");
    assert_eq!(outcome, CameraOutcome::TooOld);
    assert_eq!(est.counts().poses_too_old, 1);
    let outcome = est.fuse_camera(&CameraPose { capture_s: 0.07, q: Configuration::zeros() }).expect("fuse");
    assert!(matches!(outcome, CameraOutcome::Fused(_)), "{outcome:?}");
    // Older than the last event pushed, even though the ring no longer holds it.
    assert_eq!(
        est.apply_torque(0.08, &Torque::zeros()),
        Err(Error::OutOfOrder { what: "estimator event time" })
    );
    assert_eq!(est.estimate_at(1.0).map(|e| e.is_some()), Ok(true));
    assert_eq!(est.estimate_at(0.5), Err(Error::OutOfOrder { what: "estimate time" }));
}

#[test]
fn every_setting_is_validated_and_bad_inputs_are_errors() {
    let good = EstimatorConfig::<f64>::paper(5e-4, 2e-3);
    assert!(Estimator::<f64, 8>::new(good).is_ok());
    type Spoil = fn(&mut EstimatorConfig<f64>);
    let cases: [(&str, Spoil); 6] = [
        ("camera_position_noise_m", |c| c.camera_position_noise_m = -1.0),
        ("camera_heading_noise_rad", |c| c.camera_heading_noise_rad = f64::NAN),
        ("acceleration_noise[1]", |c| c.acceleration_noise[1] = 0.0),
        ("blind_after_s", |c| c.blind_after_s = f64::INFINITY),
        ("encoder_counts_per_rev", |c| c.encoder_counts_per_rev = Some(0)),
        ("hitch_offset_std_m", |c| c.hitch_offset_std_m = -0.1),
    ];
    for (name, spoil) in cases {
        let mut c = good;
        spoil(&mut c);
        assert_eq!(Estimator::<f64, 8>::new(c).err(), Some(Error::InvalidParameter { name }));
    }
    assert_eq!(Estimator::<f64, 1>::new(good).err(), Some(Error::InvalidParameter { name: "history" }));
    let mut est: Estimator<f64, 8> = Estimator::new(good).expect("config");
    let bad = CameraPose { capture_s: 0.0, q: Configuration::new(f64::NAN, 0.0, 0.0, 0.0) };
    assert_eq!(est.fuse_camera(&bad), Err(Error::NonFinite { what: "camera pose" }));
    assert_eq!(
        est.apply_torque(0.0, &Torque::new(f64::NAN, 0.0)),
        Err(Error::NonFinite { what: "applied torque" })
    );
    assert_eq!(est.estimate_at(f64::NAN), Err(Error::NonFinite { what: "estimate time" }));
    let _ = (DELTA_L, THETA0);
}
