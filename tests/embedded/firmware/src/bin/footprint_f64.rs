//! Footprint of one f64 controller (sampled RAFLDC on the paper path): the same frame as
//! footprint-none plus one controller update (scripts/bench-embedded.sh).
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use ttwr_firmware::footprint::{controller_digest, inputs_digest, print_and_finish};

#[entry]
fn main() -> ! {
    // The other type's inputs are digested as in footprint-none.
    print_and_finish("footprint-f64", controller_digest::<f64>(), inputs_digest::<f32>())
}
