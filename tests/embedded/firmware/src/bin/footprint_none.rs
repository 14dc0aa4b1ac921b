//! Footprint baseline: the inputs and the digest of the footprint binaries without the
//! controller (scripts/bench-embedded.sh subtracts its section sizes).
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use ttwr_firmware::footprint::{inputs_digest, print_and_finish};

#[entry]
fn main() -> ! {
    print_and_finish("footprint-none", Some(inputs_digest::<f32>()), inputs_digest::<f64>())
}
