//! The reference shared by the runs of a batch (docs/sweep-reference-cache.md): a batch that
//! shares gives every job the `summary.json` entry, byte for byte, of the same job run alone;
//! the table holds exactly what the flatness map gives, where the loops ask for it; and two
//! jobs share a table only when everything the reference depends on is the same, bit for bit.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use ttwr_core::closed_loop::Timing;
use ttwr_core::flat::{Circle, PaperPath, Trajectory};
use ttwr_core::reference::{Direction, Reference};
use ttwr_core::robust::RobustController;
use ttwr_sim::run::share_references;
use ttwr_sim::run::{Job, run_job, run_jobs};
use ttwr_sim::scenario::TrajectorySpec;
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::scenario::builtins::builtin_reverse;
use ttwr_sim::scenario::builtins::spline_builtin;
use ttwr_sim::scenario::robust_config;
use ttwr_sim::scenario::{ReferenceKey, ReferenceTable};
use ttwr_sim::{ControllerChoice, Mode, Scenario, Simulation};

/// Every field of a reference as bits (its angles are NaN at the midpoints, where `==` fails).
fn bits(r: &Reference<f64>) -> [u64; 16] {
    [
        r.t_s,
        r.xr,
        r.yr,
        r.th1r,
        r.sin_th1r,
        r.cos_th1r,
        r.th0r,
        r.u1r,
        r.omega1r,
        r.u2r,
        r.du1r,
        r.domega1r,
        r.du2r,
        r.tan_psi_r,
        r.dtan_psi_r,
        r.ddtan_psi_r,
    ]
    .map(f64::to_bits)
}

/// A run's outcome as text: its `summary.json` entry, or its error.
fn text(r: Result<ttwr_sim::Summary, ttwr_sim::SimError>) -> String {
    match r {
        Ok(s) => serde_json::to_string(&s).unwrap(),
        Err(e) => format!("error: {e}"),
    }
}

/// Scenarios of several kinds of trajectory: the paper path (with the case-1 effects), a
/// circle tracked in reverse, the forward-reverse path (stop-and-go), a spline with stops and
/// the paper path sampled into a spline; each shortened to `duration_s` where it is longer.
fn trajectories(duration_s: f64) -> Vec<Scenario> {
    let mut out = vec![
        builtin("paper-case1").unwrap(),
        builtin_reverse("reverse-circle").unwrap(),
        builtin_reverse("forward-reverse").unwrap(),
        spline_builtin("spline-stop-and-go").unwrap(),
        spline_builtin("spline-paper").unwrap(),
    ];
    for s in &mut out {
        s.duration_s = s.duration_s.min(duration_s);
    }
    out
}

/// `s` with its plant moved by `f` (what a Monte Carlo draws): the reference stays the same.
fn perturbed(s: &Scenario, f: f64) -> Scenario {
    let mut s = s.clone();
    s.plant.m0_kg *= f;
    s.plant.i1_kgm2 *= 2.0 - f;
    s.plant.d0_m = 0.02 * (f - 0.7);
    s
}

#[test]
fn a_shared_batch_gives_every_job_the_summary_it_has_alone() {
    // Interleaved: the jobs of one trajectory are apart, and each table serves both modes and
    // every controller of its trajectory.
    let mut jobs = Vec::new();
    for f in [0.8, 1.25] {
        for mode in [Mode::Continuous, Mode::Sampled] {
            for controller in ControllerChoice::ALL {
                for s in trajectories(30.0) {
                    jobs.push(Job::new(perturbed(&s, f), controller, mode, None));
                }
            }
        }
    }
    let shares = share_references(jobs.iter().map(Some));
    assert!(shares.iter().all(Option::is_some), "every trajectory has several jobs");
    let distinct = (0..jobs.len())
        .filter(|&i| (0..i).all(|j| !shares[i].as_ref().unwrap().shares_with(shares[j].as_ref().unwrap())));
    assert_eq!(distinct.count(), 5, "one table per trajectory");
    let shared: Vec<String> = run_jobs(&jobs, Some(2), &|| ()).into_iter().map(text).collect();
    let alone: Vec<String> = jobs.iter().map(|j| text(run_job(j))).collect();
    for (i, (a, b)) in shared.iter().zip(&alone).enumerate() {
        assert_eq!(a, b, "job {i}: {} {:?} {:?}", jobs[i].scenario.name, jobs[i].controller, jobs[i].mode);
    }
    // Not only refusals: the batch has runs that survive and runs that fail.
    assert!(alone.iter().any(|s| s.contains("\"survived\":true")));
    assert!(alone.iter().any(|s| s.contains("\"survived\":false")));
}

#[test]
fn the_table_holds_the_map_where_the_loops_ask_for_it() {
    for scenario in trajectories(10.0) {
        let table = ReferenceTable::build(&scenario, true).unwrap();
        let flat = scenario.trajectory.flat(&scenario.controller).unwrap();
        // The configuration the table serves is the one every controller of the run uses.
        for choice in [ControllerChoice::Fldc, ControllerChoice::RafldcSat] {
            let sim = Simulation::new(&scenario, choice, Mode::Continuous).unwrap();
            let cfg = *sim.controller().reference_config();
            assert!(
                table.lookup(0.0, &cfg, true).is_some(),
                "{}: {choice:?} misses the table",
                scenario.name
            );
        }
        let robust = RobustController::new(robust_config(&scenario.controller, scenario.dt_s), flat.clone())
            .unwrap()
            .with_direction(scenario.direction);
        let cfg = *robust.reference_config();
        let timing = Timing { dt_s: scenario.dt_s, steps: scenario.steps() };
        assert_eq!(table.len() as u64, 2 * timing.steps + 1);
        for k in 0..=timing.steps {
            // The instants exactly as `run_continuous` computes them.
            let t = timing.time_s(k);
            let got = table.lookup(t, &cfg, true);
            assert_eq!(
                got.map(|r| bits(&r)),
                Reference::at(&flat, t, &cfg).ok().map(|r| bits(&r)),
                "t = {t}"
            );
            if k < timing.steps {
                let mid = t + 0.5 * timing.dt_s;
                let got = table.lookup(mid, &cfg, false);
                let want = Reference::at_without_angles(&flat, mid, &cfg).ok();
                assert_eq!(got.map(|r| bits(&r)), want.map(|r| bits(&r)), "t = {mid}");
                // Asked the other way, the entry is not the one asked for.
                assert!(table.lookup(mid, &cfg, true).is_none());
            }
            assert!(table.lookup(t, &cfg, false).is_none());
        }
        // Off the grid, or for another configuration: not in the table.
        assert!(table.lookup(0.25 * scenario.dt_s, &cfg, true).is_none());
        assert!(table.lookup(f64::NAN, &cfg, true).is_none());
        assert!(table.lookup(-0.0, &cfg, true).is_none());
        assert!(table.lookup(timing.time_s(timing.steps + 1), &cfg, true).is_none());
        let mut other = cfg;
        other.direction =
            if cfg.direction == Direction::Forward { Direction::Reverse } else { Direction::Forward };
        assert!(table.lookup(0.0, &other, true).is_none());
        other = cfg;
        other.d_m = f64::from_bits(cfg.d_m.to_bits() + 1);
        assert!(table.lookup(0.0, &other, true).is_none());
    }
}

#[test]
fn every_input_of_the_reference_is_in_the_key() {
    let base = builtin("paper-case1").unwrap();
    let key = |s: &Scenario| ReferenceKey::of(s).unwrap();
    let changes: [fn(&mut Scenario); 9] = [
        |s| s.dt_s = 0.0005,
        |s| s.duration_s = 40.0,
        |s| s.direction = Direction::Reverse,
        |s| s.controller.params.d1_m = 0.18,
        |s| s.controller.min_ref_speed_mps = 0.002,
        |s| s.controller.max_abs_psi_rad = 1.2,
        |s| {
            s.trajectory =
                TrajectorySpec::Builtin(Trajectory::Paper(PaperPath { r: 21.0, ..PaperPath::default() }))
        },
        |s| s.trajectory = spline_builtin("spline-paper").unwrap().trajectory,
        |s| s.trajectory = builtin_reverse("reverse-circle").unwrap().trajectory,
    ];
    for (i, change) in changes.iter().enumerate() {
        let mut s = base.clone();
        change(&mut s);
        assert_ne!(key(&s), key(&base), "change {i}");
    }
    // What the reference does not depend on: the plant, the disturbance, the gains, the initial
    // state, the sampling period.
    let mut s = perturbed(&base, 1.2);
    s.disturbance.as_mut().unwrap().amplitude = 0.1;
    s.controller.k_dynamic = [5.0, 5.0];
    s.controller.sample_period_s = 0.01;
    s.initial.q[0] += 0.1;
    assert_eq!(key(&s), key(&base));
    // JSON writes NaN and ±∞ alike as `null`: such a trajectory has no key, and never shares.
    for r in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut s = base.clone();
        s.trajectory = TrajectorySpec::Builtin(Trajectory::Paper(PaperPath { r, ..PaperPath::default() }));
        assert!(ReferenceKey::of(&s).is_none(), "r = {r}");
    }
}

/// A circle of five numbers, each either one of a few values (so that equal ones come up) or
/// any finite one; −0 and +0 both among them.
fn circle_fields() -> impl Strategy<Value = [f64; 5]> {
    let field = prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(0.4),
        Just(f64::from_bits(0.4f64.to_bits() + 1)),
        -10.0..10.0f64
    ];
    [field.clone(), field.clone(), field.clone(), field.clone(), field]
}

fn circle(f: [f64; 5]) -> Scenario {
    let mut s = builtin("paper-ideal").unwrap();
    s.duration_s = 0.1;
    let c = Circle { cx_m: f[0], cy_m: f[1], radius_m: f[2], rate_radps: f[3], phase_rad: f[4] };
    s.trajectory = TrajectorySpec::Builtin(Trajectory::Circle(c));
    s
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Two trajectories share a table exactly when all their numbers have the same bits.
    #[test]
    fn different_trajectories_never_share(a in circle_fields(), b in circle_fields()) {
        let (sa, sb) = (circle(a), circle(b));
        let same = a.map(f64::to_bits) == b.map(f64::to_bits);
        prop_assert_eq!(ReferenceKey::of(&sa) == ReferenceKey::of(&sb), same);
        let jobs = [sa.clone(), sb.clone(), sa, sb].map(|s| Job::new(s, ControllerChoice::Fldc, Mode::Continuous, None));
        let shares = share_references(jobs.iter().map(Some));
        let share = |i: usize| shares[i].as_ref().unwrap();
        prop_assert!(share(0).shares_with(share(2)) && share(1).shares_with(share(3)));
        prop_assert_eq!(share(0).shares_with(share(1)), same);
    }
}
