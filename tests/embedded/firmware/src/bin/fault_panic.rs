//! A firmware that panics: it checks that the panic handler ends QEMU with a non-zero status
//! (panic-halt would hang it until the caller's timeout).
#![no_std]
#![no_main]

use core::hint::black_box;
use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use ttwr_firmware::finish;

#[entry]
fn main() -> ! {
    hprintln!("ttwr firmware: fault-panic");
    let table = [1_u32, 2, 3, 4];
    // An index the optimiser cannot see, so the bounds check stays and fails at run time.
    let index = black_box(table.len() + 3);
    let value = table.get(index).copied();
    #[allow(clippy::panic)]
    let Some(value) = value else { panic!("index {index} out of bounds (intended)") };
    hprintln!("unexpectedly read {}", value);
    finish(true)
}
