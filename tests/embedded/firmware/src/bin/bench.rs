//! The benchmark of the paper-ideal RAFLDC loop (scripts/bench-embedded.sh; run QEMU with
//! `-icount shift=0`): instructions per controller update and per plant period in f32 and f64,
//! the update's stages, the float functions' costs, and the stack depth of an update and of a
//! whole run ([`ttwr_firmware::bench`]).
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use ttwr_loop::ClosedLoop;

#[entry]
fn main() -> ! {
    ttwr_firmware::bench::main::<ClosedLoop<f32>, ClosedLoop<f64>>("bench")
}
