//! Behaviour pinned across refactors: every `summary.json` entry of `ttwr-sim paper` and of
//! `ttwr-sim paper --mode sampled` must match the stored copies in `golden/`, made before the
//! closed-loop engine moved into `ttwr-core` (commit cae7614): the same keys, strings, flags and
//! counts, and every number within [`REL_TOL`] relative. Until the closed-form reduced dynamics
//! (issue #14) the files were byte-identical; those change the last bits of the arithmetic, as
//! strict IEEE allows, and the case-study figures may move by no more than 1e-9 relative.
//! Regenerate the copies only for a change that is meant to change the printed results, and say
//! so in the commit.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use ttwr_sim::run::{Job, run_jobs};
use ttwr_sim::scenario::builtins::{self, NAMES};
use ttwr_sim::{ControllerChoice, Mode};

/// The largest relative change of any figure that a change of the arithmetic's last bits may make.
const REL_TOL: f64 = 1e-9;

/// The summaries of every built-in paper scenario with every controller, in `NAMES` ×
/// `ControllerChoice::ALL` order, with `nudge` applied to each scenario first.
fn paper_summaries(mode: Mode, nudge: impl Fn(&mut ttwr_sim::Scenario)) -> Vec<Value> {
    let mut jobs = Vec::new();
    for name in NAMES {
        let mut scenario = builtins::builtin(name).unwrap();
        nudge(&mut scenario);
        for controller in ControllerChoice::ALL {
            jobs.push(Job::new(scenario.clone(), controller, mode, None));
        }
    }
    let summaries: Vec<_> = run_jobs(&jobs, None, &|| ()).into_iter().map(Result::unwrap).collect();
    summaries.iter().map(|s| serde_json::to_value(s).unwrap()).collect()
}

/// The initial x moved by one unit in the last place: the smallest change of a run's input.
fn one_ulp(s: &mut ttwr_sim::Scenario) {
    s.initial.q[0] = f64::from_bits(s.initial.q[0].to_bits() + 1);
}

/// The largest relative difference of two numbers, 0 for equal ones (both zero included).
fn relative(a: f64, b: f64) -> f64 {
    if a == b { 0.0 } else { (a - b).abs() / a.abs().max(b.abs()) }
}

/// A run's failure text with its numbers taken out (each run of digits and points becomes `#`):
/// what failed, not when or by how much.
fn failure_kind(v: &Value) -> Option<String> {
    let mut kind = String::new();
    for c in v.as_str()?.chars() {
        if c.is_ascii_digit() || c == '.' {
            if !kind.ends_with('#') {
                kind.push('#');
            }
        } else {
            kind.push(c);
        }
    }
    Some(kind)
}

/// Walks `now` and `stored` together: every path that differs in anything but a number (or the
/// time in a failure's text) is an error; `worst` gets the largest relative difference of the
/// numbers and its path.
fn compare(path: &str, now: &Value, stored: &Value, worst: &mut (f64, String)) -> Result<(), String> {
    match (now, stored) {
        (Value::Number(a), Value::Number(b)) => {
            // Counts too: a failing run's sample count follows its failure time.
            let d = relative(a.as_f64().unwrap(), b.as_f64().unwrap());
            if d > worst.0 {
                *worst = (d, path.to_owned());
            }
            Ok(())
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => a
            .iter()
            .zip(b)
            .enumerate()
            .try_for_each(|(i, (x, y))| compare(&format!("{path}[{i}]"), x, y, worst)),
        (Value::Object(a), Value::Object(b)) if a.keys().eq(b.keys()) => {
            a.iter().try_for_each(|(k, x)| compare(&format!("{path}.{k}"), x, &b[k], worst))
        }
        _ if now == stored => Ok(()),
        (Value::String(_), Value::String(_))
            if path.ends_with(".failure") && failure_kind(now) == failure_kind(stored) =>
        {
            Ok(())
        }
        _ => Err(format!("{path}: {now} != {stored}")),
    }
}

fn label(v: &Value) -> String {
    format!("{} {}", v["scenario"].as_str().unwrap_or("?"), v["controller"].as_str().unwrap_or("?"))
}

/// Every run against its stored copy. A run that survives must match to [`REL_TOL`]: the same
/// keys, strings and flags, every number within 1e-9 relative. A run that fails (jackknife,
/// divergence) is chaotic near its end (`failing_runs_are_chaotic_*`): one ulp of its input moves
/// its failure by seconds or changes what fails first, so no change of rounding can keep its
/// figures; it must still fail.
fn check(mode: Mode, stored: &str) {
    let now = paper_summaries(mode, |_| ());
    let stored: Vec<Value> = serde_json::from_str(stored).unwrap();
    assert_eq!(now.len(), stored.len());
    for (now, stored) in now.iter().zip(&stored) {
        let run = format!("paper --mode {} {}", mode.name(), label(stored));
        assert_eq!(label(now), label(stored));
        if stored["failure"].is_null() {
            let mut worst = (0.0, String::new());
            if let Err(e) = compare("", now, stored, &mut worst) {
                panic!("{run}: differs from the stored copy at {e}");
            }
            eprintln!("{run}: largest relative change {:.2e} at {}", worst.0, worst.1);
            assert!(
                worst.0 <= REL_TOL,
                "{run}: {} moved by {:.3e} relative (at most {REL_TOL:e})",
                worst.1,
                worst.0
            );
        } else {
            assert_eq!(now["survived"], Value::Bool(false), "{run}: failed in the stored copy, survives now");
            assert!(now["failure"].is_string(), "{run}: no failure reported");
            eprintln!("{run}: {} (stored: {})", now["failure"], stored["failure"]);
        }
    }
}

/// Why failing runs are held only to failing: one ulp of the initial x moves the figures of
/// some failing runs by more than 1e-9 (or changes their windows, or what fails first), while
/// every surviving run stays within 1e-11 of itself.
fn chaos(mode: Mode) {
    let now = paper_summaries(mode, |_| ());
    let nudged = paper_summaries(mode, one_ulp);
    let mut failing_spread: f64 = 0.0;
    for (now, nudged) in now.iter().zip(&nudged) {
        let mut spread = (0.0, String::new());
        if let Err(e) = compare("", nudged, now, &mut spread) {
            spread = (f64::INFINITY, e);
        }
        eprintln!("{} {}: one ulp of x0 moves {} by {:.2e}", mode.name(), label(now), spread.1, spread.0);
        if now["failure"].is_null() {
            assert!(spread.0 < 1e-11, "{}: a surviving run moved by {:.2e}", label(now), spread.0);
        } else {
            failing_spread = failing_spread.max(spread.0);
        }
    }
    assert!(failing_spread > REL_TOL, "no failing run is sensitive beyond {REL_TOL:e}: hold them to it");
}

#[test]
fn failing_runs_are_chaotic_continuous() {
    chaos(Mode::Continuous);
}

#[test]
fn failing_runs_are_chaotic_sampled() {
    chaos(Mode::Sampled);
}

#[test]
fn paper_continuous_summaries_match_the_stored_copy() {
    check(Mode::Continuous, include_str!("golden/paper-continuous.summary.json"));
}

#[test]
fn paper_sampled_summaries_match_the_stored_copy() {
    check(Mode::Sampled, include_str!("golden/paper-sampled.summary.json"));
}

#[test]
fn scenario_files_written_before_the_refactor_still_load_as_the_same_scenarios() {
    // `ttwr-sim show NAME` of every built-in scenario as written at commit 846bd27, before the
    // scenario embedded the core's configuration types (pretty-printed nested arrays and all).
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/show");
    let mut loaded = 0;
    for name in NAMES {
        let text = std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap();
        let scenario = ttwr_sim::Scenario::from_toml(&text).unwrap();
        assert_eq!(scenario, builtins::builtin(name).unwrap(), "{name}");
        // and today's `show` reads back to the same scenario
        assert_eq!(ttwr_sim::Scenario::from_toml(&scenario.to_toml().unwrap()).unwrap(), scenario);
        loaded += 1;
    }
    assert_eq!(loaded, NAMES.len());
}
