//! Behaviour pinned across refactors: every `summary.json` entry of `ttwr-sim paper` and of
//! `ttwr-sim paper --mode sampled` must stay byte-identical to the stored copies in `golden/`,
//! made before the closed-loop engine moved into `ttwr-core` (commit cae7614). A change that
//! moves any digit of any metric of any run fails here; regenerate the copies only for a change
//! that is meant to change the printed results, and say so in the commit.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ttwr_sim::builtins::{self, NAMES};
use ttwr_sim::runner::{Job, run_jobs};
use ttwr_sim::{ControllerChoice, Mode};

fn paper_summaries(mode: Mode) -> String {
    let mut jobs = Vec::new();
    for name in NAMES {
        let scenario = builtins::builtin(name).unwrap();
        for controller in ControllerChoice::ALL {
            jobs.push(Job::new(scenario.clone(), controller, mode, None));
        }
    }
    let summaries: Vec<_> = run_jobs(&jobs, None, &|| ()).into_iter().map(Result::unwrap).collect();
    serde_json::to_string_pretty(&summaries).unwrap()
}

fn check(mode: Mode, stored: &str) {
    let now = paper_summaries(mode);
    if now != stored {
        let line = now.lines().zip(stored.lines()).position(|(a, b)| a != b);
        panic!(
            "paper --mode {} summaries differ from the stored copy (first differing line: {:?})",
            mode.name(),
            line.map(|l| (l + 1, now.lines().nth(l), stored.lines().nth(l)))
        );
    }
}

#[test]
fn paper_continuous_summaries_are_byte_identical_to_the_stored_copy() {
    check(Mode::Continuous, include_str!("golden/paper-continuous.summary.json"));
}

#[test]
fn paper_sampled_summaries_are_byte_identical_to_the_stored_copy() {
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
