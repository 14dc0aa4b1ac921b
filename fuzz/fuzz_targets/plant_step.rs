//! One RK4 plant step of every built-in scenario on arbitrary finite and non-finite state,
//! torque and time: an error or a state, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::Vector2;
use ttwr_core::Configuration;
use ttwr_core::kinematics::Trig;
use ttwr_core::plant::Plant as _;
use ttwr_sim::scenario::builtins::{NAMES, builtin};
use ttwr_sim::plant::PlantState;
use ttwr_sim::{ControllerChoice, Mode, Simulation};

fn numbers(data: &[u8]) -> impl Iterator<Item = f64> + '_ {
    data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
}

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else { return };
    let Ok(scenario) = builtin(NAMES[usize::from(which) % NAMES.len()]) else { return };
    let Ok(sim) = Simulation::new(&scenario, ControllerChoice::RafldcSat, Mode::Continuous) else { return };
    let mut n = numbers(rest);
    let mut next = || n.next().unwrap_or(0.0);
    let t = next();
    let state = PlantState {
        q: Configuration::new(next(), next(), next(), next()),
        nu: Vector2::new(next(), next()),
    };
    let (tau, _) = sim.plant().saturate(&Vector2::new(next(), next()));
    let ctx = sim.plant().context(t);
    let _ = sim.plant().measured_u(&ctx, &state, &Trig::new(&state.q));
    if let Ok(s) = sim.hold_step(&ctx, t, &state, &tau) {
        let _ = s.q.norm() + s.nu.norm();
    }
});
