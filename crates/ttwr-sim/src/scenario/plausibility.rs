//! Plausibility of the physical parameters: a scenario whose vehicle is far outside the
//! envelope of a tractor–trailer (a hitch offset a million times the trailer, a planet-sized
//! mass, a torque limit that cannot move the robot) is refused unless it says
//! `allow_implausible = true`. The bounds are wide: they catch typos and unit mistakes, not
//! unusual robots.

use crate::error::SimError;
use crate::scenario::Scenario;
use ttwr_core::params::VehicleParams;

/// Longest and shortest lengths relative to the trailer length d1: |d0|, |a0|, |a1|, r, b
/// must be at most this many d1, and r, b at least d1 divided by it.
pub const MAX_LENGTH_RATIO: f64 = 10.0;
/// The trailer length d1 \[m\] must lie in this range.
pub const D1_RANGE_M: [f64; 2] = [1e-3, 100.0];
/// Mass over d1³ [kg/m³] (paper: 183; a car trailer ~50) must lie in this range.
pub const DENSITY_RANGE: [f64; 2] = [0.1, 1e5];
/// Radius of gyration √(I/m) over d1 (paper: 0.37 and 0.29) must lie in this range.
pub const GYRATION_RANGE: [f64; 2] = [1e-3, 10.0];
/// The gravity-free acceleration 2·τ_max / (r·(m0 + m1)) [m/s²] that the torque limit allows
/// (paper case 1: 62) must lie in this range.
pub const ACCELERATION_RANGE: [f64; 2] = [1e-2, 1e5];

const HINT: &str = "set allow_implausible = true to run it anyway";

fn refuse(field: String, reason: String) -> SimError {
    SimError::InvalidScenario {
        field,
        reason: format!("{reason}: implausible for a tractor-trailer ({HINT})"),
    }
}

fn within(v: f64, range: [f64; 2]) -> bool {
    v >= range[0] && v <= range[1]
}

/// Checks one parameter set, its fields reported under `prefix` (`plant`, `controller.params`).
///
/// # Errors
/// [`SimError::InvalidScenario`] naming the field, its value and the bound.
pub fn check_params(prefix: &str, p: &VehicleParams<f64>) -> Result<(), SimError> {
    let d1 = p.d1_m;
    if !within(d1, D1_RANGE_M) {
        return Err(refuse(
            format!("{prefix}.d1_m"),
            format!("{d1:.3e} m is outside [{:e}, {:e}] m", D1_RANGE_M[0], D1_RANGE_M[1]),
        ));
    }
    for (name, v) in [("d0_m", p.d0_m), ("a0_m", p.a0_m), ("a1_m", p.a1_m), ("r_m", p.r_m), ("b_m", p.b_m)] {
        if v.abs() > MAX_LENGTH_RATIO * d1 {
            return Err(refuse(
                format!("{prefix}.{name}"),
                format!(
                    "|{name}| = {v:.3e} m is {:.3e} × d1_m ({d1} m), at most {MAX_LENGTH_RATIO}",
                    v.abs() / d1
                ),
            ));
        }
    }
    for (name, v) in [("r_m", p.r_m), ("b_m", p.b_m)] {
        if v < d1 / MAX_LENGTH_RATIO / 100.0 {
            return Err(refuse(
                format!("{prefix}.{name}"),
                format!("{v:.3e} m is tiny against d1_m ({d1} m)"),
            ));
        }
    }
    for (name, m, i) in [("m0_kg", p.m0_kg, p.i0_kgm2), ("m1_kg", p.m1_kg, p.i1_kgm2)] {
        let density = m / (d1 * d1 * d1);
        if !within(density, DENSITY_RANGE) {
            return Err(refuse(
                format!("{prefix}.{name}"),
                format!(
                    "{m:.3e} kg is {density:.3e} kg per d1_m³, outside [{:e}, {:e}]",
                    DENSITY_RANGE[0], DENSITY_RANGE[1]
                ),
            ));
        }
        let gyration = (i / m).sqrt() / d1;
        if !within(gyration, GYRATION_RANGE) {
            let field = if name == "m0_kg" { "i0_kgm2" } else { "i1_kgm2" };
            return Err(refuse(
                format!("{prefix}.{field}"),
                format!(
                    "{i:.3e} kg·m² gives a radius of gyration of {gyration:.3e} × d1_m, outside [{:e}, {:e}]",
                    GYRATION_RANGE[0], GYRATION_RANGE[1]
                ),
            ));
        }
    }
    Ok(())
}

/// Checks the plant, the controller's model, every parameter set the jumps lead to, and the
/// torque limit.
///
/// # Errors
/// [`SimError::InvalidScenario`] naming the field, its value and the bound.
pub fn check(s: &Scenario) -> Result<(), SimError> {
    check_params("plant", &s.plant)?;
    check_params("controller.params", &s.controller.params)?;
    let mut p = s.plant;
    for j in &s.parameter_jumps {
        p = j.apply(&p);
        check_params("parameter_jumps (the plant after a jump)", &p)?;
    }
    if let Some(t) = s.tau_max_nm {
        let a = 2.0 * t / (s.plant.r_m * (s.plant.m0_kg + s.plant.m1_kg));
        if !within(a, ACCELERATION_RANGE) {
            return Err(refuse(
                "tau_max_nm".to_owned(),
                format!(
                    "{t:.3e} N·m gives the robot at most {a:.3e} m/s² (2·tau_max / (r·(m0 + m1))), outside [{:e}, {:e}] m/s²",
                    ACCELERATION_RANGE[0], ACCELERATION_RANGE[1]
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn why(edit: impl Fn(&mut Scenario)) -> String {
        let mut s = Scenario::default();
        edit(&mut s);
        check(&s).err().map(|e| e.to_string()).unwrap_or_default()
    }

    #[test]
    fn the_paper_passes_and_absurd_values_say_which_field() {
        for name in crate::scenario::builtins::NAMES {
            check(&crate::scenario::builtins::builtin(name).unwrap()).unwrap();
        }
        assert!(why(|s| s.plant.d0_m = 1e6).contains("`plant.d0_m`"));
        assert!(why(|s| s.plant.m0_kg = 1e30).contains("`plant.m0_kg`"));
        assert!(why(|s| s.plant.m0_kg = 1e-30).contains("`plant.m0_kg`"));
        assert!(why(|s| s.plant.i1_kgm2 = 1e9).contains("`plant.i1_kgm2`"));
        assert!(why(|s| s.controller.params.a0_m = 50.0).contains("`controller.params.a0_m`"));
        assert!(why(|s| s.plant.d1_m = 1e4).contains("`plant.d1_m`"));
        let e = why(|s| s.tau_max_nm = Some(1e-12));
        assert!(e.contains("`tau_max_nm`") && e.contains("allow_implausible = true"), "{e}");
        assert!(why(|s| s.tau_max_nm = Some(1.0)).is_empty());
    }
}
