//! Runs through the sensor models and the state estimator (docs/estimator.md): the
//! `[sensors]` table's validation, a camera-only run against perfect feedback, determinism by
//! seed, a lost camera as a recorded failure, encoders, and the estimator's log channel.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ttwr_sim::log::{CAMERA_FIELDS, CAMERA_TOPIC, ESTIMATE_FIELDS, ESTIMATE_TOPIC, McapSink};
use ttwr_sim::record::NullSink;
use ttwr_sim::record::Summary;
use ttwr_sim::scenario::Scenario;
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::scenario::{CameraSpec, EncodersSpec, SensorsSpec};
use ttwr_sim::{ControllerChoice, Mode, Simulation};

fn with_camera(name: &str, camera: CameraSpec, encoders: Option<EncodersSpec>) -> Scenario {
    let mut s = builtin(name).unwrap();
    s.sensors = Some(SensorsSpec { camera, encoders, estimator: None });
    s
}

fn run(s: &Scenario, mode: Mode) -> Summary {
    Simulation::new(s, ControllerChoice::Robust, mode).unwrap().run(&mut NullSink).unwrap()
}

fn rms_ey_40_50(s: &Summary) -> f64 {
    s.windows.get("40-50").unwrap().as_ref().unwrap().rms_ey
}

#[test]
fn every_bad_sensor_field_is_named_before_anything_runs() {
    let base = builtin("paper-ideal").unwrap().to_toml().unwrap();
    let cases = [
        ("[sensors.camera]\nrate_hz = -30.0\n", "sensors.camera.rate_hz"),
        ("[sensors.camera]\nrate_hz = nan\n", "sensors.camera.rate_hz"),
        ("[sensors.camera]\nlatency_s = -0.01\n", "sensors.camera.latency_s"),
        ("[sensors.camera]\nlatency_s = 11.0\n", "sensors.camera.latency_s"),
        ("[sensors.camera]\nlatency_jitter_s = inf\n", "sensors.camera.latency_jitter_s"),
        ("[sensors.camera]\nposition_noise_m = -1e-3\n", "sensors.camera.position_noise_m"),
        ("[sensors.camera]\nheading_noise_rad = nan\n", "sensors.camera.heading_noise_rad"),
        ("[sensors.camera]\ndrop_probability = 1.5\n", "sensors.camera.drop_probability"),
        ("[sensors.camera]\n[sensors.encoders]\ncounts_per_rev = 0\n", "sensors.encoders.counts_per_rev"),
        ("[sensors.camera]\n[sensors.estimator]\nblind_after_s = 0.0\n", "sensors.estimator.blind_after_s"),
    ];
    for (table, field) in cases {
        let err = Scenario::from_toml(&format!("{base}\n{table}")).unwrap_err().to_string();
        assert!(err.contains(field), "{table:?}: {err}");
        assert_eq!(err.lines().count(), 1, "one line: {err}");
    }
    let unknown =
        Scenario::from_toml(&format!("{base}\n[sensors.camera]\nfps = 30.0\n")).unwrap_err().to_string();
    assert!(unknown.contains("fps"), "{unknown}");
    let missing = Scenario::from_toml(&format!("{base}\n[sensors.encoders]\n")).unwrap_err().to_string();
    assert!(missing.contains("camera"), "{missing}");
    // Through sensors FLDC runs sampled only.
    let s = with_camera("paper-ideal", CameraSpec::default(), None);
    let err = Simulation::new(&s, ControllerChoice::Fldc, Mode::Continuous).unwrap_err().to_string();
    assert!(err.contains("sensors"), "{err}");
}

#[test]
fn a_scenario_with_sensors_round_trips_through_toml() {
    let s = with_camera(
        "paper-case1",
        CameraSpec { latency_s: 0.066, drop_probability: 0.1, seed: 7, ..CameraSpec::default() },
        Some(EncodersSpec { counts_per_rev: 512 }),
    );
    let text = s.to_toml().unwrap();
    assert!(text.contains("[sensors.camera]") && text.contains("[sensors.encoders]"), "{text}");
    assert_eq!(Scenario::from_toml(&text).unwrap(), s);
    // Without sensors the file is as before: no [sensors] table.
    assert!(!builtin("paper-case1").unwrap().to_toml().unwrap().contains("sensors"));
}

#[test]
fn the_camera_alone_tracks_the_ideal_path_as_well_as_perfect_feedback() {
    // The goal of docs/estimator.md, §8 on paper-ideal, sampled at 33 ms, 33 ms latency.
    let perfect = run(&builtin("paper-ideal").unwrap(), Mode::Sampled);
    let camera = run(&with_camera("paper-ideal", CameraSpec::default(), None), Mode::Sampled);
    assert!(camera.survived, "{:?}", camera.failure);
    let (a, b) = (rms_ey_40_50(&camera), rms_ey_40_50(&perfect));
    assert!(a < b + 0.005, "camera {a} m against perfect feedback {b} m");
    let e = camera.estimator.as_ref().expect("an estimator summary");
    assert_eq!(e.frames_exposed, 1501);
    assert!(e.poses_fused >= 1499 && e.poses_gated == 0, "{e:?}");
    assert!(e.rms_position_error_m < 2e-3 && e.rms_theta1_error_rad < 1e-2, "{e:?}");
    assert!(perfect.estimator.is_none());
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_seed_another() {
    let s1 = with_camera("paper-ideal", CameraSpec { seed: 3, ..CameraSpec::default() }, None);
    let s2 = with_camera("paper-ideal", CameraSpec { seed: 4, ..CameraSpec::default() }, None);
    let (a, b, c) = (run(&s1, Mode::Sampled), run(&s1, Mode::Sampled), run(&s2, Mode::Sampled));
    assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&b).unwrap());
    assert_ne!(rms_ey_40_50(&a), rms_ey_40_50(&c));
}

#[test]
fn a_lost_camera_ends_the_run_as_a_recorded_failure() {
    // Every frame is lost: no estimate ever, the run fails once the wait exceeds the limit.
    let camera = CameraSpec { drop_probability: 1.0, ..CameraSpec::default() };
    let s = run(&with_camera("paper-ideal", camera, None), Mode::Sampled);
    assert!(!s.survived);
    let failure = s.failure.unwrap();
    assert!(
        failure.starts_with("t = 1.023 s: estimator blind: no camera pose fused for 1.023 s"),
        "{failure}"
    );
    assert!(s.t_end < 1.1, "{}", s.t_end);
    // With frames lost at 30 % the estimator predicts across the gaps and the run survives.
    let camera = CameraSpec { drop_probability: 0.3, ..CameraSpec::default() };
    let s = run(&with_camera("paper-ideal", camera, None), Mode::Sampled);
    assert!(s.survived, "{:?}", s.failure);
    let e = s.estimator.unwrap();
    assert!(e.frames_dropped > 300 && e.frames_dropped < 600, "{e:?}");
}

#[test]
fn encoders_sharpen_the_velocity_estimate_in_a_run() {
    let camera = CameraSpec::default();
    let without = run(&with_camera("paper-ideal", camera, None), Mode::Sampled).estimator.unwrap();
    let with = run(&with_camera("paper-ideal", camera, Some(EncodersSpec::default())), Mode::Sampled)
        .estimator
        .unwrap();
    assert!(with.rms_v0_error_mps < 0.5 * without.rms_v0_error_mps, "{with:?} against {without:?}");
    assert!(with.rms_omega0_error_radps < 0.5 * without.rms_omega0_error_radps);
}

#[test]
fn the_log_holds_one_estimate_message_per_control_instant() {
    let s = with_camera("paper-ideal", CameraSpec::default(), None);
    let sim = Simulation::new(&s, ControllerChoice::Robust, Mode::Sampled).unwrap();
    let mut buf = std::io::Cursor::new(Vec::new());
    let summary = {
        let mut sink = McapSink::new(&mut buf, &sim).unwrap();
        sim.run(&mut sink).unwrap()
    };
    let bytes = buf.into_inner();
    let (mut estimates, mut poses) = (Vec::new(), Vec::new());
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == ESTIMATE_TOPIC || m.channel.topic == CAMERA_TOPIC {
            assert_eq!(m.channel.message_encoding, "json");
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            if m.channel.topic == ESTIMATE_TOPIC { estimates.push(v) } else { poses.push(v) }
        }
    }
    // A pose per frame delivered: every frame but those still in flight at the end.
    assert_eq!(poses.len() as u64, summary.estimator.as_ref().unwrap().poses_fused);
    for v in &poses {
        for name in CAMERA_FIELDS {
            assert!(v.get(name).and_then(serde_json::Value::as_f64).is_some(), "{name} in {v}");
        }
        assert!(v["t"].as_f64().unwrap() - v["capture_t"].as_f64().unwrap() >= 0.033 - 1e-9);
    }
    let e = summary.estimator.unwrap();
    // Every control instant (every 33 ms over 50 s: 1516) but the first, when the first frame
    // (latency 33 ms) has not arrived yet.
    assert_eq!(estimates.len(), 1515);
    assert_eq!(e.samples, 1515);
    for v in &estimates {
        for name in ESTIMATE_FIELDS {
            assert!(v.get(name).is_some(), "{name} missing in {v}");
        }
    }
    // The logged errors are the summary's: the RMS position error from the log's fields.
    let n = estimates.len() as f64;
    let sq: f64 = estimates
        .iter()
        .map(|v| v["x_err"].as_f64().unwrap().powi(2) + v["y_err"].as_f64().unwrap().powi(2))
        .sum();
    assert!(((sq / n).sqrt() - e.rms_position_error_m).abs() < 1e-12);
}

#[test]
fn the_estimator_is_never_overconfident_on_the_ideal_run() {
    // NEES of (q, ν), 6 degrees of freedom, from 1 s on: a consistent filter has mean 6 and 95 %
    // of its samples inside [1.24, 14.45]. This one is tuned for the disturbed scenarios too,
    // so it is pessimistic on the ideal plant (measured: 86 % inside, mean 3.2 at latency 0);
    // an overconfident filter (mean above 6, many samples above the upper bound) fails here.
    let camera = CameraSpec { latency_s: 0.0, ..CameraSpec::default() };
    let e = run(&with_camera("paper-ideal", camera, None), Mode::Sampled).estimator.unwrap();
    assert!(e.nees_undefined == 0, "{e:?}");
    assert!(e.mean_nees > 2.0 && e.mean_nees < 6.0, "mean NEES {}", e.mean_nees);
    assert!(e.nees_inside_95 > 0.8, "inside the 95 % bounds: {}", e.nees_inside_95);
}
