//! One configuration vocabulary: the scenario embeds the core's types (serde in the core), and
//! the core's validation, called once through `Scenario::validate`, names the field as it is
//! written in the file.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ttwr_core::dynamic_control::{ControllerKind, RobustTerm};
use ttwr_core::flat::{Circle, Lemniscate, Line, PaperPath, Trajectory};
use ttwr_core::kinematic_law::KinematicGains;
use ttwr_sim::scenario::TrajectorySpec;
use ttwr_sim::{Scenario, SimError};

#[test]
fn every_trajectory_kind_round_trips_through_toml_as_the_core_type() {
    let kinds = [
        Trajectory::Paper(PaperPath { r: 18.0, period_s: 40.0, scale_m: 0.03 }),
        Trajectory::Circle(Circle { cx_m: 0.1, cy_m: -0.2, radius_m: 0.5, rate_radps: 0.2, phase_rad: 0.3 }),
        Trajectory::Line(Line { x0_m: 0.0, y0_m: 1.0, vx_mps: 0.05, vy_mps: 0.0 }),
        Trajectory::Lemniscate(Lemniscate { cx_m: 0.0, cy_m: 0.0, half_width_m: 0.6, rate_radps: 0.1 }),
    ];
    for t in kinds {
        let s = Scenario { trajectory: t.into(), ..Scenario::default() };
        let back = Scenario::from_toml(&s.to_toml().unwrap()).unwrap();
        assert_eq!(back.trajectory, t.into());
    }
}

#[test]
fn a_trajectory_table_as_written_before_loads_with_its_defaults() {
    // `kind` tags the table; the paper path's fields and the circle's phase default.
    let s = Scenario::from_toml("[trajectory]\nkind = \"paper\"\n").unwrap();
    assert_eq!(s.trajectory, Trajectory::Paper(PaperPath::default()).into());
    let c = "[trajectory]\nkind = \"circle\"\ncx_m = 0.0\ncy_m = 0.0\nradius_m = 0.5\nrate_radps = 0.1\n";
    let TrajectorySpec::Builtin(Trajectory::Circle(circle)) = Scenario::from_toml(c).unwrap().trajectory
    else {
        panic!()
    };
    assert_eq!(circle.phase_rad, 0.0);
}

#[test]
fn unknown_trajectory_fields_and_kinds_are_refused() {
    for text in [
        "[trajectory]\nkind = \"paper\"\nradius_m = 1.0\n",
        "[trajectory]\nkind = \"spiral\"\n",
        "[trajectory]\nkind = \"line\"\nx0_m = 0.0\n",
    ] {
        assert!(matches!(Scenario::from_toml(text), Err(SimError::Toml(_))), "{text}");
    }
}

#[test]
fn kinematic_gains_are_written_as_an_array() {
    let s = Scenario::from_toml("[controller]\nk_kinematic = [11.0, 36.0, 16.0]\n").unwrap();
    assert_eq!(s.controller.k_kinematic, KinematicGains { k1: 11.0, k2: 36.0, k3: 16.0 });
    assert!(s.to_toml().unwrap().contains("k_kinematic = [11.0, 36.0, 16.0]"));
}

#[test]
fn the_controller_kind_has_a_tagged_serde_form() {
    let sat: ControllerKind<f64> = ControllerKind::rafldc_sat();
    let json = serde_json::to_string(&sat).unwrap();
    assert_eq!(serde_json::from_str::<ControllerKind<f64>>(&json).unwrap(), sat);
    let sign: ControllerKind<f64> = serde_json::from_str(
        r#"{"kind": "rafldc", "beta": [1.0, 2.0, 3.0, 4.0], "robust": {"term": "sign"}}"#,
    )
    .unwrap();
    assert_eq!(sign, ControllerKind::Rafldc { beta: [1.0, 2.0, 3.0, 4.0], robust: RobustTerm::Sign });
    assert_eq!(
        serde_json::from_str::<ControllerKind<f64>>(r#"{"kind": "fldc"}"#).unwrap(),
        ControllerKind::Fldc
    );
}

/// The field and the reason of a scenario that validation refuses.
fn refusal(toml: &str) -> (String, String) {
    match Scenario::from_toml(toml) {
        Err(SimError::InvalidScenario { field, reason }) => (field, reason),
        other => panic!("{toml}: expected an invalid field, got {other:?}"),
    }
}

#[test]
fn the_core_validation_names_the_field_as_the_file_writes_it() {
    let cases = [
        ("[controller]\nk_kinematic = [10.0, -1.0, 15.0]\n", "controller.k_kinematic[1]", "positive"),
        ("[controller]\nk_dynamic = [20.0, 0.0]\n", "controller.k_dynamic[1]", "positive"),
        ("[controller]\nbeta = [1.0, -1.0, 1.0, 1.0]\n", "controller.beta[1]", "non-negative"),
        ("[controller]\nphi = 0.0\n", "controller.phi", "positive"),
        ("[controller]\nmax_abs_psi_rad = 1.6\n", "controller.max_abs_psi_rad", "(0, pi/2)"),
        ("[controller]\nmin_ref_speed_mps = -1.0\n", "controller.min_ref_speed_mps", "positive"),
        ("[controller.params]\nd0_m = 0.04\n", "controller.params.d0_m", "on-axle"),
        ("[controller.params]\nm1_kg = -0.3\n", "controller.params.m1_kg", "positive"),
        (
            "[controller.robust]\nobserver_bandwidth_radps = 0.0\n",
            "controller.robust.observer_bandwidth_radps",
            "positive",
        ),
        (
            "[controller.robust.supervisor]\nexit_abs_psi_rad = 1.4\n",
            "controller.robust.supervisor.exit_abs_psi_rad",
            "below",
        ),
        (
            "[controller.robust]\nhitch_offset_m = 0.5\n",
            "controller.robust.hitch_offset_m",
            "half the trailer",
        ),
        (
            "[controller.robust]\ninertia_uncertainty = 1.0\n",
            "controller.robust.inertia_uncertainty",
            "[0, 1)",
        ),
        (
            "[controller.robust]\ninertia_uncertainty = -0.1\n",
            "controller.robust.inertia_uncertainty",
            "[0, 1)",
        ),
        (
            "[controller.robust]\ninertia_adaptation_s = -1.0\n",
            "controller.robust.inertia_adaptation_s",
            "non-negative",
        ),
        ("[controller]\nsample_period_s = 0.0335\n", "controller.sample_period_s", "multiple"),
        (
            "[trajectory]\nkind = \"line\"\nx0_m = nan\ny0_m = 0.0\nvx_mps = 0.1\nvy_mps = 0.0\n",
            "trajectory.x0_m",
            "finite",
        ),
    ];
    for (toml, field, reason) in cases {
        let (f, r) = refusal(toml);
        assert_eq!(f, field, "{toml}");
        assert!(r.contains(reason), "{toml}: {r}");
    }
}
