//! The `robust` controller closed on the simulator's plant: the scenario table as a
//! survival test with generous error bounds (the exact figures are in the README), the
//! supervisor's hand-over on case 2, bounded estimates under sustained saturation, the inner
//! loop's discrete-time design at 33 ms, and f32 against f64.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::{Matrix4, Vector2};
use ttwr_core::flat::Trajectory;
use ttwr_core::plant::Plant as _;
use ttwr_core::robust::supervisor::SupervisorMode;
use ttwr_core::robust::{RobustConfig, RobustController};
use ttwr_core::{Configuration, Torque};
use ttwr_sim::plant::PlantState;
use ttwr_sim::record::NullSink;
use ttwr_sim::scenario::Scenario;
use ttwr_sim::scenario::builtins::{NAMES, builtin};
use ttwr_sim::scenario::robust_config;
use ttwr_sim::{ControllerChoice, Mode, Simulation};

/// RMS (e_x, e_y) over 40–50 s [m], or `None` if the run did not survive.
fn rms_40_50(name: &str, mode: Mode) -> Option<(f64, f64)> {
    let scenario = builtin(name).unwrap();
    let summary =
        Simulation::new(&scenario, ControllerChoice::Robust, mode).unwrap().run(&mut NullSink).unwrap();
    if !summary.survived {
        return None;
    }
    let w = summary.windows.get("40-50").unwrap().as_ref().unwrap();
    Some((w.rms_ex, w.rms_ey))
}

#[test]
fn robust_survives_every_paper_scenario_in_both_modes() {
    // A generous bound: the goals of the issue are 2–20 mm (the exact figures are in the README).
    for mode in [Mode::Continuous, Mode::Sampled] {
        for name in NAMES {
            let (ex, ey) = rms_40_50(name, mode).unwrap_or_else(|| panic!("{name} {mode}: did not survive"));
            assert!(ex < 0.025 && ey < 0.025, "{name} {mode}: rms e_x {ex}, e_y {ey}");
        }
    }
}

/// Steps the robust controller by hand on a scenario's plant with a zero-order hold of
/// `per_sample` plant steps; calls `each` after every sample.
fn closed_loop(
    scenario: &Scenario,
    period_s: f64,
    mut each: impl FnMut(
        f64,
        &PlantState,
        &ttwr_core::robust::RobustOutput<f64>,
        &ttwr_core::robust::RobustState<f64>,
    ),
) -> PlantState {
    let sim = Simulation::new(scenario, ControllerChoice::Fldc, Mode::Sampled).unwrap();
    let controller =
        RobustController::new(robust_config(&scenario.controller, period_s), sim.controller().flat().clone())
            .unwrap();
    let mut state = controller.initial_state();
    let mut plant = sim
        .plant()
        .initial_state(Configuration::from(scenario.initial.q), scenario.initial.u.into())
        .unwrap();
    let dt = scenario.dt_s;
    let per_sample = (period_s / dt).round() as u64;
    let mut held = Torque::zeros();
    for k in 0..scenario.steps() {
        let t = k as f64 * dt;
        if k % per_sample == 0 {
            let out = controller.step(&mut state, t, &plant.q, &plant.nu).unwrap();
            let (tau, _) = sim.plant().saturate(&out.tau);
            each(t, &plant, &out, &state);
            held = tau;
        }
        let ctx = sim.plant().context(t);
        plant = sim.hold_step(&ctx, t, &plant, &held).unwrap();
    }
    plant
}

#[test]
fn supervisor_recovers_case_2_and_hands_over_once() {
    let scenario = builtin("paper-case2").unwrap();
    for period_s in [0.001, 0.033] {
        let mut modes: Vec<(f64, SupervisorMode)> = Vec::new();
        closed_loop(&scenario, period_s, |t, _, out, _| {
            if modes.last().is_none_or(|(_, m)| *m != out.mode) {
                modes.push((t, out.mode));
            }
        });
        // (70) lies on the law's singularity: recovery from the first sample, hand-over within
        // 20 s, tracking at the end (the disturbance step at 25 s may call the supervisor in
        // again for a moment: that is its job).
        assert_eq!(modes[0], (0.0, SupervisorMode::Recovering));
        let (t_hand, mode) = modes[1];
        assert_eq!(mode, SupervisorMode::Tracking);
        assert!(t_hand > 1.0 && t_hand < 20.0, "h = {period_s}: hand-over at {t_hand} s");
        assert_eq!(modes.last().unwrap().1, SupervisorMode::Tracking, "h = {period_s}: {modes:?}");
        assert!(modes.len() <= 4, "h = {period_s}: the supervisor chatters: {modes:?}");
    }
}

#[test]
fn estimates_stay_bounded_under_sustained_saturation() {
    // A disturbance three times the actuator limit: nothing can reject it. The estimate, its
    // rate and the torque must stay bounded and finite whatever happens to the tracking.
    let mut scenario = builtin("paper-case1").unwrap();
    scenario.duration_s = 35.0;
    scenario.disturbance.as_mut().unwrap().amplitude = 3.0;
    let bound = scenario.controller.robust.disturbance_max_nm;
    let mut samples = 0;
    closed_loop(&scenario, 0.033, |_, plant, out, state| {
        samples += 1;
        let obs = state.observer();
        assert!(obs.estimate_nm().iter().all(|v| v.abs() <= bound), "{:?}", obs.estimate_nm());
        assert!(obs.compensation_nm().iter().all(|v| v.abs() <= bound));
        assert!(obs.rate_nmps().iter().all(|v| v.is_finite() && v.abs() <= bound / 0.033 + 1e-9));
        assert!(out.tau.iter().all(|v| v.abs() <= 1.0 + 1e-12));
        assert!(plant.nu.iter().all(|v| v.is_finite()));
    });
    assert_eq!(samples, (35.0_f64 / 0.033).ceil() as usize);
}

#[test]
fn inner_loop_error_dynamics_are_stable_at_33_ms() {
    // The linearised error dynamics of one channel at period h (docs/robust.md, §3):
    // x = (ε, e_δ, e_δ̇) with ε the velocity error in units of torque (G·ε), e the observer errors.
    //   ε⁺ = p_K·ε + h·(e_δ + h·e_δ̇)      (the compensation misses by the prediction error)
    //   (e_δ, e_δ̇)⁺ = [[1 − α, h(1 − α)], [−β/h, 1 − β]]·(e_δ, e_δ̇)
    // The spectral radius must be max(e^(−K h), e^(−ω_o h)) < 1 with the configured gains.
    for h in [0.001, 0.033, 0.1] {
        let config = RobustConfig::<f64>::paper(h);
        let kd = config.velocity_gain()[1];
        let p_k = 1.0 - kd * h;
        let obs = ttwr_core::robust::observer::DisturbanceObserver::<f64>::new(
            config.settings.observer_bandwidth_radps,
            1.0,
        );
        let (alpha, beta) = obs.gains_for_period(h);
        let a = Matrix4::new(
            p_k,
            h,
            h * h,
            0.0, //
            0.0,
            1.0 - alpha,
            h * (1.0 - alpha),
            0.0, //
            0.0,
            -beta / h,
            1.0 - beta,
            0.0, //
            0.0,
            0.0,
            0.0,
            0.0,
        );
        let radius = a.complex_eigenvalues().iter().map(|e| e.norm()).fold(0.0, f64::max);
        let expected = (-20.0 * h).exp().max((-config.settings.observer_bandwidth_radps * h).exp());
        assert!((radius - expected).abs() < 1e-6 && radius < 1.0, "h = {h}: {radius} vs {expected}");
    }
    // And on the real plant: a 0.5 N·m differential torque step at 33 ms is rejected: the yaw-rate
    // error is back below 0.01 rad/s within 0.5 s of the onset.
    let mut scenario = builtin("paper-ideal").unwrap();
    scenario.duration_s = 12.0;
    scenario.disturbance = Some(ttwr_sim::scenario::DisturbanceSpec {
        amplitude: 0.5,
        rates_radps: [0.0, 0.0],
        onset_s: 10.0,
        level: ttwr_sim::scenario::DisturbanceLevel::Torque,
    });
    // D = 0.5·(sin(πt/20), −sin(πt/20)): a ≈ ±0.5 N·m differential step at 10 s (sin = 1 there).
    scenario.disturbance.as_mut().unwrap().rates_radps =
        [std::f64::consts::PI / 20.0, -std::f64::consts::PI / 20.0];
    let mut worst_late = 0.0_f64;
    let mut worst_early = 0.0_f64;
    closed_loop(&scenario, 0.033, |t, _, out, _| {
        if t > 10.5 {
            worst_late = worst_late.max(out.eps.amax());
        } else if t > 10.0 {
            worst_early = worst_early.max(out.eps.amax());
        }
    });
    assert!(worst_early > 0.05, "the step must be felt: {worst_early}");
    assert!(worst_late < 0.01, "velocity error after the step: {worst_late}");
}

#[test]
fn f32_and_f64_controllers_close_the_same_loop() {
    f32_and_f64_close_the_same_loop(1.0, 0.0);
}

#[test]
fn f32_and_f64_controllers_learning_the_inertia_close_the_same_loop() {
    // A plant at 0.7 of the model, where the adapter has something to learn.
    f32_and_f64_close_the_same_loop(0.7, 0.5);
}

/// Two closed loops on the same f64 plant (masses and inertias × `factor`), one with the
/// controller in f32: the loop is contracting, so round-off must not move the robot by more
/// than a millimetre.
fn f32_and_f64_close_the_same_loop(factor: f64, inertia_adaptation_s: f64) {
    let mut scenario = builtin("paper-case1").unwrap();
    scenario.plant.m0_kg *= factor;
    scenario.plant.m1_kg *= factor;
    scenario.plant.i0_kgm2 *= factor;
    scenario.plant.i1_kgm2 *= factor;
    scenario.controller.robust.inertia_adaptation_s = inertia_adaptation_s;
    let mut config32 = RobustConfig::paper(0.033_f32);
    config32.settings.inertia_adaptation_s = inertia_adaptation_s as f32;
    let c32 = RobustController::<f32, Trajectory<f32>>::new(
        config32,
        Trajectory::Paper(ttwr_core::flat::PaperPath::default()),
    )
    .unwrap();
    let mut path64 = Vec::new();
    closed_loop(&scenario, 0.033, |_, plant, _, _| path64.push(plant.q));
    let sim = Simulation::new(&scenario, ControllerChoice::Fldc, Mode::Sampled).unwrap();
    let mut s32 = c32.initial_state();
    let mut plant = sim
        .plant()
        .initial_state(Configuration::from(scenario.initial.q), scenario.initial.u.into())
        .unwrap();
    let mut held = Torque::zeros();
    let mut worst = 0.0_f64;
    let mut sample = 0;
    for k in 0..scenario.steps() {
        let t = k as f64 * scenario.dt_s;
        if k % 33 == 0 {
            let q = plant.q.map(|v| v as f32);
            let nu = Vector2::new(plant.nu[0] as f32, plant.nu[1] as f32);
            let out = c32.step(&mut s32, t as f32, &q, &nu).unwrap();
            held = sim.plant().saturate(&out.tau.map(f64::from)).0;
            worst = worst.max((plant.q.xy() - path64[sample].xy()).amax());
            sample += 1;
        }
        plant = sim.hold_step(&sim.plant().context(t), t, &plant, &held).unwrap();
    }
    assert_eq!(sample, path64.len());
    assert!(worst < 1e-3, "f32 and f64 loops differ by {worst} m");
}

#[test]
fn hitch_offset_is_learned_on_the_off_axle_plant_and_ignored_on_axle() {
    for (name, d0) in [("paper-case3-offaxle-only", 0.04), ("paper-case3", 0.04), ("paper-case1", 0.0)] {
        let scenario = builtin(name).unwrap();
        for period_s in [0.001, 0.033] {
            let mut last = (0.0, 0.0);
            closed_loop(&scenario, period_s, |_, _, _, state| {
                last = (state.hitch().estimate_m(), state.hitch().offset_in_use_m());
            });
            let (estimate, in_use) = last;
            assert!((estimate - d0).abs() < 0.004, "{name}, h = {period_s}: d0 estimate {estimate}");
            if d0 == 0.0 {
                assert_eq!(in_use, 0.0, "{name}: an on-axle robot must keep the paper's law exactly");
            }
        }
    }
}

/// `paper-case1` with every mass and inertia of the plant scaled by `factor` and no disturbance,
/// `robust` with the given inertia uncertainty: (survived, RMS e_y over 40–50 s).
fn light_plant_run(factor: f64, inertia_uncertainty: f64, mode: Mode) -> (bool, f64) {
    scaled_plant_run(factor, 0.0, |robust| robust.inertia_uncertainty = inertia_uncertainty, mode)
}

/// `paper-case1` with every mass and inertia of the plant scaled by `factor`, disturbance
/// amplitude `amplitude_nm`, the robust settings changed by `settings`: (survived, RMS e_y over
/// 40–50 s).
fn scaled_plant_run(
    factor: f64,
    amplitude_nm: f64,
    settings: impl FnOnce(&mut ttwr_core::robust::RobustSettings<f64>),
    mode: Mode,
) -> (bool, f64) {
    let mut scenario = builtin("paper-case1").unwrap();
    scenario.disturbance.as_mut().unwrap().amplitude = amplitude_nm;
    let p = &mut scenario.plant;
    p.m0_kg *= factor;
    p.m1_kg *= factor;
    p.i0_kgm2 *= factor;
    p.i1_kgm2 *= factor;
    settings(&mut scenario.controller.robust);
    let summary =
        Simulation::new(&scenario, ControllerChoice::Robust, mode).unwrap().run(&mut NullSink).unwrap();
    let ey = summary.windows.get("40-50").unwrap().as_ref().map_or(f64::INFINITY, |w| w.rms_ey);
    (summary.survived, ey)
}

#[test]
fn an_observer_designed_for_the_inertia_error_holds_a_light_plant_at_33_ms() {
    // docs/robust.md §3.1: at 33 ms the inner loop with ω_o = 50 rad/s is unstable for a plant
    // more than 27 % lighter than the model; designed for ±50 % it tracks.
    let (_, ey_default) = light_plant_run(0.65, 0.0, Mode::Sampled);
    let (survived, ey_designed) = light_plant_run(0.65, 0.5, Mode::Sampled);
    assert!(ey_default > 0.1, "the default observer should lose this plant: {ey_default}");
    assert!(survived && ey_designed < 0.005, "{ey_designed}");
    let config = robust_config(&builtin("paper-case1").unwrap().controller, 0.033);
    let mut designed = config;
    designed.settings.inertia_uncertainty = 0.5;
    assert!((designed.observer_bandwidth_radps() - 11.4).abs() < 0.3);
    assert_eq!(config.observer_bandwidth_radps(), config.settings.observer_bandwidth_radps);
}

#[test]
fn the_inertia_uncertainty_leaves_continuous_runs_bit_for_bit() {
    // At 1 ms the design keeps ω_o exactly, so the whole run is the same.
    let mut scenario = builtin("paper-case1").unwrap();
    let run = |s: &Scenario| {
        let summary = Simulation::new(s, ControllerChoice::Robust, Mode::Continuous)
            .unwrap()
            .run(&mut NullSink)
            .unwrap();
        assert!(summary.survived);
        format!("{:?}", summary.windows)
    };
    let before = run(&scenario);
    scenario.controller.robust.inertia_uncertainty = 0.5;
    assert_eq!(run(&scenario), before);
}

#[test]
fn learning_the_inertia_holds_light_and_heavy_plants_at_33_ms() {
    // docs/robust.md §3.2: with T_a = 0.5 s a plant at 0.6 of the model, which the nominal
    // inner loop loses at 33 ms, tracks; a heavy plant under the case-1 step is not taught a
    // wrong inertia by the step (the regressor is Φ's surprise, not Φ).
    let adapt = |r: &mut ttwr_core::robust::RobustSettings<f64>| r.inertia_adaptation_s = 0.5;
    for (factor, amplitude) in [(0.6, 0.0), (0.6, 0.65), (0.75, 0.65), (1.4, 0.65), (1.0, 0.65)] {
        let (survived, ey) = scaled_plant_run(factor, amplitude, adapt, Mode::Sampled);
        assert!(survived && ey < 0.008, "x{factor}, A = {amplitude}: {ey}");
    }
    let (_, ey_nominal_model) = scaled_plant_run(0.6, 0.0, |_| (), Mode::Sampled);
    assert!(ey_nominal_model > 0.1, "{ey_nominal_model}");
    // The estimate itself: the tractor's mass of the 0.6 plant, learnt within 5 s.
    let mut scenario = builtin("paper-case1").unwrap();
    scenario.plant.m0_kg *= 0.6;
    scenario.plant.m1_kg *= 0.6;
    scenario.plant.i0_kgm2 *= 0.6;
    scenario.plant.i1_kgm2 *= 0.6;
    scenario.controller.robust.inertia_adaptation_s = 0.5;
    scenario.duration_s = 5.0;
    let mut theta = [0.0; 4];
    closed_loop(&scenario, 0.033, |_, _, _, state| theta = *state.inertia().relative_error());
    assert!((theta[0] + 0.4).abs() < 0.05 && theta[2] < -0.15 && theta[2] > -0.5, "{theta:?}");
}

#[test]
fn learning_the_inertia_keeps_every_paper_scenario_in_both_modes() {
    for mode in [Mode::Continuous, Mode::Sampled] {
        for name in NAMES {
            let mut scenario = builtin(name).unwrap();
            scenario.controller.robust.inertia_adaptation_s = 0.5;
            let summary = Simulation::new(&scenario, ControllerChoice::Robust, mode)
                .unwrap()
                .run(&mut NullSink)
                .unwrap();
            assert!(summary.survived, "{name} {mode}");
            let w = summary.windows.get("40-50").unwrap().as_ref().unwrap();
            assert!(w.rms_ex < 0.025 && w.rms_ey < 0.025, "{name} {mode}: {} {}", w.rms_ex, w.rms_ey);
        }
    }
}

#[test]
fn a_supervisor_that_takes_over_only_near_the_laws_limit_spares_the_step_at_33_ms() {
    // docs/robust.md §5: sampled at 33 ms the case-1 torque step pushes |ψ| past 1.2 rad for a
    // few samples; the manoeuvre that steered the hitch to 0.5 rad cost more than the excursion.
    // Taking over above 1.45 rad and handing back below 1.35 keeps the law in charge.
    let rms = |name: &str, enter_exit: Option<(f64, f64)>, mode: Mode| {
        let mut scenario = builtin(name).unwrap();
        if let Some((enter, exit)) = enter_exit {
            scenario.controller.robust.supervisor.enter_abs_psi_rad = enter;
            scenario.controller.robust.supervisor.exit_abs_psi_rad = exit;
        }
        let summary =
            Simulation::new(&scenario, ControllerChoice::Robust, mode).unwrap().run(&mut NullSink).unwrap();
        assert!(summary.survived, "{name} {mode}");
        let w = summary.windows.get("40-50").unwrap().as_ref().unwrap();
        (w.rms_ex, w.rms_ey)
    };
    let late = Some((1.45, 1.35));
    assert!(rms("paper-case3", None, Mode::Sampled).1 > 0.015);
    for (name, bound) in [("paper-case1", 0.0025), ("paper-case2", 0.004), ("paper-case3", 0.006)] {
        let (ex, ey) = rms(name, late, Mode::Sampled);
        assert!(ex < bound && ey < bound, "{name}: {ex} {ey}");
    }
    // Continuous control catches the step within a millisecond: nothing changes there.
    for name in ["paper-case1", "paper-case3"] {
        assert_eq!(rms(name, late, Mode::Continuous), rms(name, None, Mode::Continuous), "{name}");
    }
}
