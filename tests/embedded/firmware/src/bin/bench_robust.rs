//! The benchmark of the robust loop on paper-case1 at Ts = 33 ms (scripts/bench-embedded.sh; run
//! QEMU with `-icount shift=0`): instructions per robust controller update and per plant period
//! in f32 and f64, the update's stages, and the stack depth of an update (the second one, which
//! also runs the observer's correction) and of a whole run ([`ttwr_firmware::bench`]).
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use ttwr_loop::robust::RobustLoop;

#[entry]
fn main() -> ! {
    ttwr_firmware::bench::main::<RobustLoop<f32>, RobustLoop<f64>>("bench-robust")
}
