//! Parking plans in the simulator (docs/planner.md, "In the simulator"): the goal problems
//! (parallel parking and a 90° bay, N = 1 and 2, and N = 3 into the bay) are planned, pass the
//! independent check, and `robust` (one trailer, through the plan as a spline with stops) or the
//! LQ law (more) drives them through their cusps with every body ≥ 2 cm clear and the last
//! trailer ≤ 3 cm from the bay; the logs hold the scene and the plan; bad
//! plan files get one line naming the cause.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::process::Command;

use ttwr_sim::Mode;
use ttwr_sim::plan::{PLAN_TOPIC, make_plan, plan_and_track};
use ttwr_sim::scenario::PlanFile;
use ttwr_sim::scenario::builtins::{PLAN_NAMES, plan_builtin};

#[test]
fn the_goal_plans_are_found_checked_and_driven() {
    let dir = tempfile::tempdir().unwrap();
    for name in PLAN_NAMES {
        let file = plan_builtin(name).unwrap();
        // Continuous for the hardest of each driver, sampled at 33 ms for every one.
        let both = name == "plan-parallel-1" || name == "plan-parallel-2";
        let modes: &[Mode] = if both { &[Mode::Sampled, Mode::Continuous] } else { &[Mode::Sampled] };
        for &mode in modes {
            let out = dir.path().join(format!("{name}-{mode}"));
            let s = plan_and_track(&file, mode, &out).unwrap();
            print!("{}", s.lines());
            assert!(s.plan.min_clearance_m >= 0.05, "{name}: plan clearance {}", s.plan.min_clearance_m);
            assert!(s.plan.max_abs_hitch_rad <= 0.8 + 1e-9, "{name}");
            // The plan ends in the bay, so the run's final error is the error against the bay.
            assert!(
                s.plan.goal_error[0] < 1e-3 && s.plan.goal_error[1].abs() < 1e-3,
                "{name}: {:?}",
                s.plan.goal_error
            );
            assert!(s.survived, "{name} {mode}: {:?}", s.failure);
            assert!(
                s.run_min_clearance_m >= 0.02,
                "{name} {mode}: driven clearance {}",
                s.run_min_clearance_m
            );
            assert!(s.final_position_error_m <= 0.03, "{name} {mode}: {}", s.final_position_error_m);
            for f in ["plan.mcap", "run.mcap", "summary.json"] {
                assert!(out.join(f).exists(), "{name}: {f}");
            }
        }
    }
}

#[test]
fn one_trailer_plans_are_driven_by_a_single_trailer_controller_through_their_stops() {
    // The plan's last axle as a timed spline with a stop at the start, each cusp and the bay.
    let dir = tempfile::tempdir().unwrap();
    for name in ["plan-parallel-1", "plan-bay90-1"] {
        let mut file = plan_builtin(name).unwrap();
        file.track.controller = Some("fldc".to_owned());
        for mode in [Mode::Sampled, Mode::Continuous] {
            let s = plan_and_track(&file, mode, &dir.path().join(format!("{name}-{mode}"))).unwrap();
            print!("{}", s.lines());
            assert!(s.survived && s.controller == "fldc", "{name} {mode}: {:?}", s.failure);
            assert!(s.run_min_clearance_m >= 0.02, "{name} {mode}: {}", s.run_min_clearance_m);
            assert!(s.final_position_error_m <= 0.03, "{name} {mode}: {}", s.final_position_error_m);
        }
    }
    // A single-trailer controller cannot drive two trailers.
    let mut file = plan_builtin("plan-bay90-2").unwrap();
    file.track.controller = Some("fldc".to_owned());
    let err = make_plan(&file).unwrap_err().to_string();
    assert!(err.contains("track.controller") && err.contains("chain-lq"), "{err}");
}

#[test]
fn the_plan_log_holds_the_scene_and_the_plan() {
    let dir = tempfile::tempdir().unwrap();
    let file = plan_builtin("plan-bay90-2").unwrap();
    let s = plan_and_track(&file, Mode::Sampled, dir.path()).unwrap();
    let bytes = std::fs::read(dir.path().join("plan.mcap")).unwrap();
    let (mut scene_ids, mut plan) = (Vec::new(), None);
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        match m.channel.topic.as_str() {
            "/scene" => {
                for e in v["entities"].as_array().unwrap() {
                    scene_ids.push(e["id"].as_str().unwrap().to_owned());
                }
            }
            t if t == PLAN_TOPIC => plan = Some(v),
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!(scene_ids, ["obstacle0", "obstacle1", "obstacle2", "plan"]);
    let plan = plan.unwrap();
    assert_eq!(plan["trailers"], 2);
    assert_eq!(plan["cusps"].as_u64().unwrap() as usize, s.plan.cusps);
    let samples = plan["samples"].as_array().unwrap();
    assert!(samples.len() > (s.plan.length_m / 0.02) as usize);
    assert_eq!(samples[0]["bodies"].as_array().unwrap().len(), 3);
    // The run's log adds the obstacles to its scene.
    let run = std::fs::read(dir.path().join("run.mcap")).unwrap();
    let obstacles = mcap::MessageStream::new(&run)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/scene")
        .flat_map(|m| {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            v["entities"]
                .as_array()
                .unwrap()
                .iter()
                .map(|e| e["id"].as_str().unwrap().to_owned())
                .collect::<Vec<_>>()
        })
        .filter(|id| id.starts_with("obstacle"))
        .count();
    assert_eq!(obstacles, 3);
}

/// Runs `ttwr-sim plan` on `toml` and returns (success, stderr).
fn plan_cli(toml: &str) -> (bool, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, toml).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ttwr-sim"))
        .args(["plan", path.to_str().unwrap(), "--out", dir.path().join("out").to_str().unwrap()])
        .output()
        .unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn bad_plan_files_get_one_line_naming_the_cause() {
    let base = plan_builtin("plan-bay90-1").unwrap().to_toml().unwrap();
    let cases: [(String, &str); 7] = [
        // The bay's goal moved into the left box.
        (base.replace("x_m = 0.0\ny_m = 0.07", "x_m = -0.3\ny_m = 0.15"), "goal"),
        (base.replacen("x_m = 0.05", "x_m = nan", 1), "non-finite value in start.x_m"),
        (base.replace("trailers = 1", "trailers = 4"), "more than 3 trailers"),
        // The start inside the right box.
        (base.replacen("x_m = 0.05\ny_m = 0.6", "x_m = 0.3\ny_m = 0.15", 1), "start footprint"),
        (base.replace("[track]", "[track]\nspeed = 1.0"), "unknown field `speed`"),
        (base.replace("max_expansions = 30000", "max_expansions = 3"), "budget"),
        (base.replace("clearance_m = 0.05", "clearance_m = -1.0"), "limits.clearance_m"),
    ];
    for (toml, cause) in cases {
        assert_ne!(toml, base, "the case for {cause} did not change the file");
        let (ok, err) = plan_cli(&toml);
        assert!(!ok && err.contains(cause) && err.trim_end().lines().count() == 1, "{cause}: {err}");
    }
}

#[test]
fn a_walled_in_bay_is_unreachable() {
    let mut file = plan_builtin("plan-bay90-1").unwrap();
    // Close the bay's mouth with a wall.
    file.plan.obstacles.push(ttwr_sim::scenario::ObstacleSpec {
        vertices: vec![[-0.45, 0.42], [0.45, 0.42], [0.45, 0.48], [-0.45, 0.48]],
    });
    let err = make_plan(&file).unwrap_err().to_string();
    assert!(err.starts_with("no plan: ") && (err.contains("unreachable") || err.contains("budget")), "{err}");
    // The plan file round-trips through TOML.
    let back = PlanFile::from_toml(&file.to_toml().unwrap()).unwrap();
    assert_eq!(back, file);
}

#[test]
fn the_documented_and_example_plan_files_parse() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let doc = std::fs::read_to_string(root.join("docs/planner.md")).unwrap();
    let block = doc.split("```toml\n").nth(1).and_then(|rest| rest.split("```").next()).unwrap();
    let file = PlanFile::from_toml(block).unwrap();
    assert_eq!(file.plan.trailers, 2);
    let mut examples = 0;
    for entry in std::fs::read_dir(root.join("examples/plans")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            PlanFile::from_toml(&std::fs::read_to_string(&path).unwrap())
                .unwrap_or_else(|e| panic!("{path:?}: {e}"));
            examples += 1;
        }
    }
    assert!(examples >= 1);
}
