//! Footprint of one f32 robust controller (paper path, Ts = 33 ms): the same frame as
//! footprint-none plus two robust updates (scripts/bench-embedded.sh).
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use ttwr_firmware::finish;
use ttwr_firmware::footprint::{digest, inputs, robust_digest};

#[entry]
fn main() -> ! {
    // The other type's inputs are digested as in footprint-none, so that only the controller
    // differs between the two binaries.
    let (t, q, u) = inputs::<f64>();
    let other = digest(core::iter::once(t).chain(q.iter().copied()).chain(u.iter().copied()));
    let Some(controller) = robust_digest::<f32>() else {
        hprintln!("footprint-robust-f32: controller error");
        finish(false)
    };
    hprintln!("footprint-robust-f32: {:016x} {:016x}", controller, other);
    finish(true)
}
