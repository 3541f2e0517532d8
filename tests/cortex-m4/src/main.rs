//! Runs [`closed_loop::run`] on the emulated Cortex-M4F and prints one line
//! per sample, the action's f32 bits in hex, then `done`, over semihosting;
//! exits QEMU with the semihosting exit call (failure on a panic).
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};

#[macro_use]
#[path = "../../support/models.rs"]
mod models;

mod closed_loop;

#[entry]
fn main() -> ! {
    closed_loop::run(|bits| hprintln!("{:08x}", bits));
    hprintln!("done");
    debug::exit(debug::EXIT_SUCCESS);
    halt()
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

/// Sleeps for good, should the exit call return (it does not under QEMU).
/// `cortex_m` is also what links the critical section semihosting's output takes.
fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
