//! Footprint of one f32 robust controller (paper path, Ts = 33 ms): the same frame as
//! footprint-none plus two robust updates (scripts/bench-embedded.sh).
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use ttwr_firmware::footprint::{inputs_digest, print_and_finish, robust_digest};

#[entry]
fn main() -> ! {
    // The other type's inputs are digested as in footprint-none.
    print_and_finish("footprint-robust-f32", robust_digest::<f32>(), inputs_digest::<f64>())
}
