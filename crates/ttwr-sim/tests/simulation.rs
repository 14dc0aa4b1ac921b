//! The simulator: the plant against the u-coordinate model, switch timing, determinism, the
//! paper-ideal tracking, failures that stop cleanly, and the MCAP log read back.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::{Vector2, Vector4};
use ttwr_core::Configuration;
use ttwr_core::dynamics::Reduced;
use ttwr_core::integrate::{StepTimes, rk4_step};
use ttwr_core::kinematics::{Trig, u_from_nu_matrix};
use ttwr_core::model::Model;
use ttwr_core::plant::Plant as _;
use ttwr_sim::log::{control_log_from_bytes, decode_control_message};

use ttwr_sim::log::{self, Event};
use ttwr_sim::log::{CONTROL_TOPIC, McapSink, SCENE_TOPIC, TF_TOPIC};
use ttwr_sim::plant::{PlantState, plant_of};
use ttwr_sim::record::NullSink;
use ttwr_sim::record::Recorder;
use ttwr_sim::scenario::Scenario;
use ttwr_sim::scenario::builtins::{NAMES, builtin, resolve};
use ttwr_sim::{ControllerChoice, Mode, SimError, Simulation};

fn short(name: &str, duration_s: f64) -> Scenario {
    let mut s = builtin(name).unwrap();
    s.duration_s = duration_s;
    s
}

#[test]
fn plant_agrees_with_the_u_coordinate_dynamics_to_round_off() {
    // Integrate the ν-plant and, independently, the paper's u-dynamics (27) with the same RK4 and
    // the same torque profile, on- and off-axle, away from |ψ| = π/2.
    for d0 in [0.0, 0.04] {
        let mut s = Scenario::default();
        s.plant.d0_m = d0;
        let plant = plant_of(&s).unwrap();
        let ctx = plant.context(0.0);
        let model = Model::new(s.plant).unwrap();
        let tau = |t: f64| Vector2::new(0.02 * (1.3 * t).sin(), 0.015 * (0.7 * t).cos());
        let mut state = PlantState { q: Configuration::new(0.1, 0.2, 0.3, 0.5), nu: Vector2::new(0.05, 0.1) };
        let mut q = state.q;
        let mut u = u_from_nu_matrix(&model, &Trig::new(&q)) * state.nu;
        // The u-dynamics' state (q, u) carried in a PlantState, its `nu` holding u.
        let f = |t: f64, x: &PlantState| {
            let r = Reduced::new(&model, &x.q, &x.nu)?;
            Ok::<_, ttwr_core::Error>(PlantState { q: r.s * x.nu, nu: r.u_dot(&x.nu, &tau(t))? })
        };
        let dt = 1e-3;
        let mut worst: f64 = 0.0;
        for k in 0..3000 {
            let t = k as f64 * dt;
            let times = StepTimes::new(t, dt);
            let r = |t: f64, st: &PlantState| {
                plant.rates(&ctx, t, st, &Trig::new(&st.q), &tau(t)).map(|r| r.as_state())
            };
            state = rk4_step(&state, &r(t, &state).unwrap(), dt, &times, r).unwrap();
            let x = PlantState { q, nu: u };
            let next = rk4_step(&x, &f(t, &x).unwrap(), dt, &times, f).unwrap();
            (q, u) = (next.q, next.nu);
            let u_plant = u_from_nu_matrix(&model, &Trig::new(&state.q)) * state.nu;
            worst = worst.max((state.q - q).abs().max()).max((u_plant - u).abs().max());
        }
        eprintln!("d0 = {d0}: nu-plant vs u-dynamics over 3 s: max difference {worst:.2e}");
        assert!(worst < 1e-10, "d0 = {d0}: {worst}");
    }
}

#[test]
fn switches_take_effect_from_the_first_step_starting_at_their_time() {
    let s = builtin("paper-case1").unwrap();
    let plant = plant_of(&s).unwrap();
    let dt = s.dt_s;
    let before = plant.context(24_999.0 * dt);
    let at = plant.context(25_000.0 * dt);
    assert!(!before.disturbance_on && at.disturbance_on);
    assert_eq!(plant.disturbance(&before, 24.9995), Vector2::zeros());
    assert!(plant.disturbance(&at, 25.0).norm() > 0.0);
    let m_before = plant.context(39_999.0 * dt).model.params().m0_kg;
    let m_at = plant.context(40_000.0 * dt).model.params().m0_kg;
    assert_eq!((m_before, m_at), (0.9, 0.9 * 1.5));
    assert_eq!(plant.context(40_000.0 * dt).model.params().i0_kgm2, 0.0035, "inertias unchanged");
    let (applied, flags) = plant.saturate(&Vector2::new(1.5, -0.3));
    assert_eq!((applied, flags), (Vector2::new(1.0, -0.3), [true, false]));
}

#[test]
fn paper_ideal_tracks_with_fldc_and_rafldc_sat() {
    for choice in [ControllerChoice::Fldc, ControllerChoice::RafldcSat] {
        let sim = Simulation::new(&builtin("paper-ideal").unwrap(), choice, Mode::Continuous).unwrap();
        let summary = sim.run(&mut NullSink).unwrap();
        assert!(summary.survived, "{choice}: {:?}", summary.failure);
        assert!((summary.t_end - 50.0).abs() < 1e-9);
        let w = summary.windows["40-50"].unwrap();
        assert_eq!(w.samples, 10_001, "both ends included");
        // observed: rms_ey ≈ 1.8 mm, heading errors ≈ 5e-4 rad
        assert!(w.rms_ex < 2.5e-3 && w.rms_ey < 2.5e-3, "{choice}: {w:?}");
        assert!(w.rms_eth1 < 1e-3 && w.rms_eth0 < 1e-3, "{choice}: {w:?}");
        assert!(w.complete);
        assert_eq!(summary.windows["0-50"].unwrap().samples, 50_001);
    }
}

#[test]
fn fldc_on_the_exact_plant_drives_eps_like_e_to_the_minus_kt() {
    // Start with u(0) = 0 ≠ u_c(0): ε must decay as e^{-20 t} on the nominal plant.
    let sim = Simulation::new(&short("paper-ideal", 0.3), ControllerChoice::Fldc, Mode::Continuous).unwrap();
    struct Eps(Vec<(f64, f64)>);
    impl ttwr_sim::record::Sink for Eps {
        fn on_loop(&mut self, r: &ttwr_sim::record::LoopRecord<'_>) -> Result<(), SimError> {
            self.0.push((r.t_s, r.out.eps.norm()));
            Ok(())
        }
    }
    let mut eps = Eps(Vec::new());
    sim.run(&mut eps).unwrap();
    let e0 = eps.0[0].1;
    for &(t, e) in eps.0.iter().step_by(50) {
        let expected = e0 * (-20.0 * t).exp();
        assert!((e - expected).abs() < 1e-6 * e0, "t = {t}: |eps| = {e}, expected {expected}");
    }
}

#[test]
fn runs_are_deterministic_bit_for_bit() {
    for mode in [Mode::Continuous, Mode::Sampled] {
        let sim = Simulation::new(&short("paper-case1", 27.0), ControllerChoice::RafldcSat, mode).unwrap();
        let (mut a, mut b) = (Recorder::default(), Recorder::default());
        let sa = sim.run(&mut a).unwrap();
        let sb = sim.run(&mut b).unwrap();
        assert_eq!(sa, sb);
        assert_eq!(a, b);
        assert_eq!(a.len(), b.len());
    }
}

#[test]
fn the_printed_failures_stop_cleanly_with_a_reason() {
    // RAFLDC with sgn(ε) diverges within about a second even without uncertainty (ERRATA).
    let sim = Simulation::new(&builtin("paper-ideal").unwrap(), ControllerChoice::Rafldc, Mode::Continuous)
        .unwrap();
    let mut rec = Recorder::default();
    let s = sim.run(&mut rec).unwrap();
    assert!(!s.survived && s.t_end < 2.0, "{s:?}");
    assert!(
        s.failure.as_deref().unwrap().contains("diverged") || s.failure.as_deref().unwrap().contains("limit")
    );
    assert_eq!(rec.len() as f64, (s.t_end / 1e-3).round() + 1.0);
    assert!(s.windows["25-50"].is_none() && s.windows["0-50"].is_some());
    assert!(!s.windows["0-50"].unwrap().complete, "a window the run did not finish is marked partial");
    // Case 2's initial condition is on the law's singularity: stops at t = 0 with the reason.
    let sim =
        Simulation::new(&builtin("paper-case2").unwrap(), ControllerChoice::Fldc, Mode::Continuous).unwrap();
    let s = sim.run(&mut NullSink).unwrap();
    assert!(!s.survived && s.t_end == 0.0);
    assert!(s.failure.unwrap().contains("e_theta1"));
}

#[test]
fn sampled_mode_holds_the_torque_and_advances_gamma_once_per_period() {
    // With Table II's β the sampled RAFLDC diverges within 0.1 s (ERRATA); small β keep it alive.
    let mut scenario = short("paper-ideal", 2.0);
    scenario.controller.beta = [0.5, 0.5, 0.5, 0.5];
    let sim = Simulation::new(&scenario, ControllerChoice::RafldcSat, Mode::Sampled).unwrap();
    let mut rec = Recorder::default();
    let s = sim.run(&mut rec).unwrap();
    assert!(s.survived, "{:?}", s.failure);
    let tau: Vec<_> = rec.tau_cmd.chunks(2).collect();
    let gamma: Vec<_> = rec.gamma_hat.chunks(4).collect();
    for k in 1..tau.len() {
        if k % 33 != 0 {
            assert_eq!(tau[k], tau[k - 1], "torque changed inside a period at step {k}");
            assert_eq!(gamma[k], gamma[k - 1]);
        }
    }
    assert_ne!(tau[33], tau[32]);
    assert_ne!(gamma[33], gamma[32]);
    // each sample records the γ̂ its held torque was computed with: γ̂(0) for the first period
    assert!(gamma[..33].iter().all(|g| g.iter().all(|v| *v == 0.0)));
    let printed =
        Simulation::new(&short("paper-ideal", 2.0), ControllerChoice::RafldcSat, Mode::Sampled).unwrap();
    assert!(!printed.run(&mut NullSink).unwrap().survived, "ERRATA: the printed RAFLDC fails when sampled");
}

/// (topic, log time, payload) of every message, as the crate's MCAP reader walks them: the
/// 3D-view topics, which the control log does not hold.
type Messages = Vec<(String, u64, Vec<u8>)>;

fn messages(bytes: &[u8]) -> Messages {
    let mut topics = std::collections::BTreeMap::new();
    let mut msgs = Vec::new();
    let end = log::scan(bytes, &mut |e| match e {
        Event::Channel(c) => {
            topics.insert(c.id, c.topic);
        }
        Event::Message(m) => {
            msgs.push((topics.get(&m.channel_id).cloned().unwrap_or_default(), m.log_time, m.data.to_vec()));
        }
        _ => {}
    })
    .unwrap();
    assert!(end.complete, "{:?}", end.problem);
    msgs
}

#[test]
fn mcap_logs_every_loop_and_is_complete_after_a_failure() {
    // A surviving continuous run: one control message per plant step, transforms every 20 ms.
    let sim = Simulation::new(&short("paper-ideal", 1.0), ControllerChoice::Fldc, Mode::Continuous).unwrap();
    let mut buf = std::io::Cursor::new(Vec::new());
    let s = {
        let mut sink = McapSink::new(&mut buf, &sim).unwrap();
        sim.run(&mut sink).unwrap()
    };
    let log = control_log_from_bytes(buf.get_ref()).unwrap();
    assert!(log.status.complete && !log.status.truncated(), "{:?}", log.status);
    assert_eq!(log.rows(), 1001);
    let msgs = messages(buf.get_ref());
    let control: Vec<_> = msgs.iter().filter(|m| m.0 == CONTROL_TOPIC).collect();
    assert_eq!(control.len(), 1001);
    let tf: Vec<_> = msgs.iter().filter(|m| m.0 == TF_TOPIC).collect();
    assert_eq!(tf.len(), 51);
    for m in &tf {
        let v: serde_json::Value = serde_json::from_slice(&m.2).expect("tf is JSON");
        let transforms = v["transforms"].as_array().unwrap();
        assert_eq!(transforms.len(), 3);
        let w = transforms[0]["rotation"]["w"].as_f64().unwrap();
        let z = transforms[0]["rotation"]["z"].as_f64().unwrap();
        assert!((w * w + z * z - 1.0).abs() < 1e-12, "unit quaternion");
        assert_eq!(transforms[1]["child_frame_id"], "tractor");
        assert_eq!(
            transforms[0]["timestamp"]["nsec"].as_u64().unwrap() as u128
                + transforms[0]["timestamp"]["sec"].as_u64().unwrap() as u128 * 1_000_000_000,
            m.1 as u128
        );
    }
    assert_eq!(msgs.iter().filter(|m| m.0 == SCENE_TOPIC).count(), 1);
    for (k, m) in control.iter().enumerate() {
        assert_eq!(m.1, k as u64 * 1_000_000, "integer-nanosecond times from the step counter");
    }
    let last = decode_control_message(&control.last().unwrap().2).unwrap();
    assert_eq!(last[0], 1.0);
    assert_eq!(log.column("t").unwrap().last(), Some(&1.0));
    assert!(log.column("tau_cmd_r").unwrap().last().unwrap().is_finite());
    assert_eq!(log.result().unwrap()["survived"], "true");
    assert!(s.survived);
    // A failing run still leaves a finished, readable file with its reason.
    let sim = Simulation::new(&builtin("paper-ideal").unwrap(), ControllerChoice::Rafldc, Mode::Continuous)
        .unwrap();
    let mut buf = std::io::Cursor::new(Vec::new());
    let s = {
        let mut sink = McapSink::new(&mut buf, &sim).unwrap();
        sim.run(&mut sink).unwrap()
    };
    let log = control_log_from_bytes(buf.get_ref()).unwrap();
    assert!(log.status.complete, "{:?}", log.status);
    let result = log.result().unwrap();
    assert_eq!(log.rows() as f64, (s.t_end / 1e-3).round() + 1.0);
    assert_eq!(result["survived"], "false");
    assert!(result["failure"].contains("diverged") || result["failure"].contains("limit"));
}

#[test]
fn disturbances_reach_the_plant_at_their_level() {
    // Torque level (33): the wheels feel τ − D. Acceleration level: u̇ shifts by exactly −D.
    use ttwr_core::dynamics::{ReducedNu, u_dot_from_nu};
    for name in ["paper-case1", "paper-case1-accel"] {
        let s = builtin(name).unwrap();
        let plant = plant_of(&s).unwrap();
        let on = plant.context(30.0);
        let mut quiet = s.clone();
        quiet.disturbance = None;
        let calm = plant_of(&quiet).unwrap();
        let off = calm.context(30.0);
        let state = PlantState { q: Configuration::new(0.1, 0.3, 1.0, 1.4), nu: Vector2::new(0.06, 0.3) };
        let tau = Vector2::new(0.2, -0.1);
        let t = 30.0;
        let trig = Trig::new(&state.q);
        let with = plant.rates(&on, t, &state, &trig, &tau).unwrap();
        let without = calm.rates(&off, t, &state, &trig, &tau).unwrap();
        let d = plant.disturbance(&on, t);
        assert!(d.norm() > 0.1);
        let u_dot = |r: &ttwr_sim::plant::PlantRates| u_dot_from_nu(on.model, &trig, &state.nu, &r.nu_dot);
        if name.ends_with("accel") {
            let shift = u_dot(&with) - u_dot(&without);
            assert!((shift + d).abs().max() < 1e-9, "{name}: u̇ shifted by {shift}, D = {d}");
        } else {
            let rn = ReducedNu::from_trig(on.model, &trig, &state.nu);
            let expected = rn.nu_dot(&state.nu, &(tau - d)).unwrap();
            assert!((with.nu_dot - expected).abs().max() < 1e-12);
            assert_eq!(with.disturbance_torque, d);
        }
    }
}

#[test]
fn sampled_logs_keep_the_3d_view_at_its_own_rate() {
    let sim = Simulation::new(&short("paper-ideal", 5.0), ControllerChoice::Fldc, Mode::Sampled).unwrap();
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut sink = McapSink::new(&mut buf, &sim).unwrap();
        sim.run(&mut sink).unwrap();
    }
    let msgs = messages(buf.get_ref());
    assert_eq!(msgs.iter().filter(|m| m.0 == TF_TOPIC).count(), 251, "every 20 ms over 5 s");
    let log = control_log_from_bytes(buf.get_ref()).unwrap();
    assert_eq!(log.rows(), 5000 / 33 + 1, "every controller sample");
}

#[test]
fn the_stepper_matches_the_sampled_mode_and_adapts_over_the_elapsed_time() {
    let mut scenario = short("paper-ideal", 0.99);
    scenario.controller.beta = [0.5, 0.5, 0.5, 0.5];
    let sim = Simulation::new(&scenario, ControllerChoice::RafldcSat, Mode::Sampled).unwrap();
    let mut rec = Recorder::default();
    sim.run(&mut rec).unwrap();
    let mut st = ttwr_sim::sim::Stepper::new(&scenario, ControllerChoice::RafldcSat).unwrap();
    for _ in 0..30 {
        let (q, u) = (st.state().q, st.u());
        st.control(&q, &u).unwrap();
        st.advance(0.033).unwrap();
    }
    let last = rec.len() - 1;
    assert!((st.state().q - Configuration::from_column_slice(&rec.q[4 * last..])).abs().max() < 1e-12);
    // calling control twice at the same instant does not adapt twice
    let (q, u) = (st.state().q, st.u());
    st.control(&q, &u).unwrap();
    let g1 = *st.gamma_hat();
    st.control(&q, &u).unwrap();
    assert_eq!(*st.gamma_hat(), g1);
}

#[test]
fn invalid_scenarios_are_rejected_with_the_field_named() {
    let cases = [
        ("dt_s = 0.0", "dt_s"),
        ("duration_s = -1.0", "duration_s"),
        ("[plant]\nm0_kg = -0.9", "plant"),
        ("[controller.params]\nd0_m = 0.04", "controller.params.d0_m"),
        ("[controller]\nsample_period_s = 0.0335", "controller.sample_period_s"),
        ("tau_max_nm = 0.0", "tau_max_nm"),
        ("windows = [[0.0, 10.0], [0.0, 10.0]]", "windows"),
        ("[initial]\nq = [0.0, 0.0, nan, 0.0]", "initial.q"),
    ];
    for (toml, field) in cases {
        match Scenario::from_toml(toml) {
            Err(SimError::InvalidScenario { field: f, .. }) => assert_eq!(f, field, "{toml}"),
            other => panic!("{toml}: {other:?}"),
        }
    }
    assert!(matches!(Scenario::from_toml("dt_s = \"fast\""), Err(SimError::Toml(_))));
    assert!(matches!(Scenario::from_toml("no_such_field = 1"), Err(SimError::Toml(_))));
    assert!(matches!(resolve("no-such-scenario"), Err(SimError::UnknownScenario(_))));
    assert!(matches!("pid".parse::<ControllerChoice>(), Err(SimError::UnknownController(_))));
}

#[test]
fn every_builtin_round_trips_through_toml() {
    for name in NAMES {
        let s = builtin(name).unwrap();
        let back = Scenario::from_toml(&s.to_toml().unwrap()).unwrap();
        assert_eq!(back, s, "{name}");
    }
    // and the accel variant differs from case 1 only by the disturbance level
    let (a, b) = (builtin("paper-case1").unwrap(), builtin("paper-case1-accel").unwrap());
    assert_ne!(a.disturbance, b.disturbance);
    assert_eq!(a.parameter_jumps, b.parameter_jumps);
    let _ = Vector4::<f64>::zeros();
}
