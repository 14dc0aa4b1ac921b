//! The robust loop on paper-case1 at Ts = 33 ms (disturbance from 25 s, masses × 1.5 from 40 s,
//! |τ| ≤ 1 N·m) in f32 and in f64, reported for the host to check (scripts/embedded.sh).
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use ttwr_firmware::run_and_report;
use ttwr_loop::robust::RobustScenario;

#[entry]
fn main() -> ! {
    let scenario = RobustScenario::<f64>::paper_case1();
    hprintln!(
        "ttwr firmware: paper-case1 closed loop, robust controller, Ts = {} s, {} RK4 steps of {} s per period, {} periods",
        scenario.period_s(),
        scenario.substeps,
        scenario.plant_step_s,
        scenario.control_steps
    );
    run_and_report(&RobustScenario::<f32>::paper_case1(), &scenario)
}
