//! One controller update (FLDC, RAFLDC, RAFLDC-sat) on arbitrary finite and non-finite time,
//! state, velocities and estimates, with arbitrary nominal parameters: an error or an output,
//! never a panic. For `robust`, three consecutive samples (observer correction, d0 estimator,
//! supervisor, off-axle stable inversion with an arbitrary prior d0) at an arbitrary period.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::Vector4;
use ttwr_core::dynamic_control::Controller;
use ttwr_core::{Configuration, Velocity};
use ttwr_sim::ControllerChoice;
use ttwr_sim::scenario::ControllerSpec;

/// f64s from the input, 8 bytes each (raw bits: NaN, infinities and subnormals included).
fn numbers(data: &[u8]) -> impl Iterator<Item = f64> + '_ {
    data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
}

fuzz_target!(|data: &[u8]| {
    let Some((&choice, rest)) = data.split_first() else { return };
    let choice = ControllerChoice::ALL[usize::from(choice) % ControllerChoice::ALL.len()];
    let mut n = numbers(rest);
    let mut next = || n.next().unwrap_or(0.0);
    let (t, q, u, g) = (
        next(),
        Configuration::new(next(), next(), next(), next()),
        Velocity::new(next(), next()),
        Vector4::new(next(), next(), next(), next()),
    );
    let mut spec = ControllerSpec::default();
    if choice != ControllerChoice::Fldc {
        // Sometimes odd (but valid) nominal parameters and gains too.
        let p = &mut spec.params;
        for (field, v) in [&mut p.m0_kg, &mut p.m1_kg, &mut p.i0_kgm2, &mut p.d1_m].into_iter().zip([
            next(),
            next(),
            next(),
            next(),
        ]) {
            if v.is_finite() && v > 0.0 {
                *field = v;
            }
        }
        let phi = next();
        if phi.is_finite() && phi > 0.0 {
            spec.phi = phi;
        }
    }
    let flat = ttwr_core::flat::Trajectory::<f64>::default();
    if choice == ControllerChoice::Robust {
        let period_s = next();
        let d0 = next();
        if d0.is_finite() {
            spec.robust.hitch_offset_m = d0;
        }
        let config = ttwr_sim::scenario::robust_config(&spec, period_s);
        if let Ok(c) = ttwr_core::robust::RobustController::new(config, &flat) {
            let mut state = c.initial_state();
            let nu = u;
            let _ = c.step(&mut state, t, &q, &nu);
            let _ = c.step(
                &mut state,
                t + g[0],
                &(q + Configuration::new(g[1], g[2], g[3], next())),
                &(nu * next()),
            );
            let _ = c.step(&mut state, t + g[0] * 2.0, &q, &Velocity::new(next(), next()));
        }
        return;
    }
    if let Ok(c) = Controller::new(ttwr_sim::scenario::controller_config(&spec, choice), &flat) {
        let _ = c.update(t, &q, &u, &g);
    }
});
