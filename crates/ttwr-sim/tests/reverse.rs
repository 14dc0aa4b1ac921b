//! The reverse-motion goals (docs/reverse.md, §5): `reverse-circle` tracks with an RMS lateral
//! error ≤ 5 mm over its last 10 s and |ψ| never beyond the jackknife limit; `reverse-park` ends
//! within 1 cm and 1° of its bay; both with |τ| ≤ 1 N·m, continuous and sampled at 33 ms.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ttwr_core::math::wrap_angle;
use ttwr_sim::builtins::{NAMES, builtin, resolve};
use ttwr_sim::builtins_reverse::{REVERSE_NAMES, reverse_park_bay};
use ttwr_sim::record::{SampleRecord, Sink};
use ttwr_sim::{ControllerChoice, Mode, SimError, Simulation};

/// Keeps (t, q, e) of every plant sample.
#[derive(Default)]
struct Samples(Vec<(f64, [f64; 4], [f64; 4])>);

impl Sink for Samples {
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        self.0.push((r.t_s, r.q.into(), r.e.into()));
        Ok(())
    }
}

fn run(name: &str, choice: ControllerChoice, mode: Mode) -> Samples {
    let scenario = builtin(name).unwrap();
    let mut samples = Samples::default();
    let summary = Simulation::new(&scenario, choice, mode).unwrap().run(&mut samples).unwrap();
    assert!(summary.survived, "{name} {choice:?} {mode:?}: {:?}", summary.failure);
    samples
}

fn max_abs_psi(s: &Samples) -> f64 {
    s.0.iter().map(|(_, q, _)| wrap_angle(q[3] - q[2]).abs()).fold(0.0, f64::max)
}

const MODES: [Mode; 2] = [Mode::Continuous, Mode::Sampled];

#[test]
fn reverse_circle_tracks_within_5_mm_rms_and_never_jackknifes() {
    let scenario = builtin("reverse-circle").unwrap();
    assert_eq!(scenario.tau_max_nm, Some(1.0));
    let limit = scenario.controller.jackknife.unwrap().limit_psi_rad;
    for choice in [ControllerChoice::Fldc, ControllerChoice::Robust] {
        for mode in MODES {
            let s = run("reverse-circle", choice, mode);
            let last: Vec<f64> =
                s.0.iter().filter(|(t, ..)| *t >= scenario.duration_s - 10.0).map(|(.., e)| e[1]).collect();
            let rms = (last.iter().map(|e| e * e).sum::<f64>() / last.len() as f64).sqrt();
            let psi = max_abs_psi(&s);
            eprintln!(
                "reverse-circle {choice:?} {mode:?}: RMS lateral error, last 10 s = {:.3} mm; max |psi| = {psi:.3} rad (limit {limit})",
                rms * 1e3
            );
            assert!(rms <= 5e-3, "RMS lateral error {rms}");
            assert!(psi < limit);
        }
    }
}

#[test]
fn reverse_park_ends_within_1_cm_and_1_degree_of_the_bay() {
    let [xb, yb, thb] = reverse_park_bay();
    let limit = builtin("reverse-park").unwrap().controller.jackknife.unwrap().limit_psi_rad;
    for choice in [ControllerChoice::Fldc, ControllerChoice::Robust] {
        for mode in MODES {
            let s = run("reverse-park", choice, mode);
            let (t, q, _) = *s.0.last().unwrap();
            let dist = (q[0] - xb).hypot(q[1] - yb);
            let heading = wrap_angle(q[2] - thb).abs();
            let psi = max_abs_psi(&s);
            eprintln!(
                "reverse-park {choice:?} {mode:?}: at t = {t} s P1 is {:.2} mm from the bay, trailer heading off by {:.3} deg; max |psi| = {psi:.3} rad",
                dist * 1e3,
                heading.to_degrees()
            );
            assert!(dist <= 0.01 && heading <= 1f64.to_radians());
            assert!(psi < limit);
        }
    }
}

#[test]
fn reverse_names_resolve_and_stay_out_of_the_paper_list() {
    for name in REVERSE_NAMES {
        assert!(!NAMES.contains(&name));
        let s = resolve(name).unwrap();
        assert_eq!(s.name, name);
        // They write out and read back (the direction and the guard are in the TOML).
        let toml = s.to_toml().unwrap();
        assert!(toml.contains("direction = \"reverse\"") && toml.contains("[controller.jackknife]"));
        assert_eq!(ttwr_sim::Scenario::from_toml(&toml).unwrap(), s);
    }
    // The paper's scenarios do not mention either field.
    assert!(!builtin("paper-ideal").unwrap().to_toml().unwrap().contains("direction"));
}

#[test]
fn bad_direction_and_guard_fields_are_errors_naming_them() {
    let e = ttwr_sim::Scenario::from_toml("direction = \"sideways\"\n").unwrap_err().to_string();
    assert!(e.contains("direction") || e.contains("sideways"), "{e}");
    let e = ttwr_sim::Scenario::from_toml("[controller.jackknife]\nlimit_psi_rad = 0.3\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("controller.jackknife.limit_psi_rad"), "{e}");
    let e =
        ttwr_sim::Scenario::from_toml("[controller.jackknife]\nlimit_rad = 0.3\n").unwrap_err().to_string();
    assert!(e.contains("limit_rad"), "{e}");
}
