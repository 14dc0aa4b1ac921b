//! Footprint baseline: the inputs and the digest of the footprint binaries without the
//! controller (scripts/bench-embedded.sh subtracts its section sizes).
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use ttwr_firmware::finish;
use ttwr_firmware::footprint::{digest, inputs};

#[entry]
fn main() -> ! {
    let (t, q, u) = inputs::<f32>();
    let (t64, q64, u64) = inputs::<f64>();
    let a = digest(core::iter::once(t).chain(q.iter().copied()).chain(u.iter().copied()));
    let b = digest(core::iter::once(t64).chain(q64.iter().copied()).chain(u64.iter().copied()));
    hprintln!("footprint-none: {:016x} {:016x}", a, b);
    finish(true)
}
