//! Runs [`closed_loop::run`] on the emulated Cortex-M4F and prints one line
//! per sample, the action's f32 bits in hex, then `done`, over semihosting;
//! exits QEMU with the semihosting exit call (failure on a panic).
#![no_std]
#![no_main]

// Linked for its critical section, which semihosting's output takes.
use cortex_m as _;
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
    loop {}
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {}
}
