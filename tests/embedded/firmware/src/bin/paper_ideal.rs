//! The paper-ideal closed loop in f32 and in f64, reported for the host to check
//! (scripts/embedded.sh).
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use ttwr_firmware::run_and_report;
use ttwr_loop::IdealLoopScenario;

#[entry]
fn main() -> ! {
    let scenario = IdealLoopScenario::<f64>::paper_ideal();
    hprintln!(
        "ttwr firmware: paper-ideal closed loop, RAFLDC with boundary layer, Ts = {} s, {} RK4 step(s) per period, {} periods",
        scenario.period_s,
        scenario.substeps,
        scenario.control_steps
    );
    run_and_report(&IdealLoopScenario::<f32>::paper_ideal(), &scenario)
}
