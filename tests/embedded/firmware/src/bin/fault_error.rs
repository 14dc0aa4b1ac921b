//! A run that must fail with an error value (a start outside the kinematic law's domain): it
//! checks that such an error reaches the exit status (non-zero) instead of being swallowed.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use ttwr_firmware::{finish, report};
use ttwr_loop::{IdealLoopScenario, run};

#[entry]
fn main() -> ! {
    hprintln!("ttwr firmware: fault-error (trailer heading 0.55 pi off the reference)");
    let mut scenario = IdealLoopScenario::<f32>::paper_ideal();
    scenario.q0[2] = -0.05 * core::f32::consts::PI;
    scenario.q0[3] = scenario.q0[2];
    finish(report(&run(&scenario)))
}
