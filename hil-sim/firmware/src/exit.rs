//! How a firmware image ends in QEMU: semihosting's exit (QEMU then exits
//! with 0 or 1), after a message where it failed; a panic is a failure.

use cortex_m_semihosting::{debug, hprintln};

/// End the run, successful or not.
pub fn exit(success: bool) -> ! {
    debug::exit(if success {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Only reached without a debugger or QEMU to end the run.
    loop {
        cortex_m::asm::bkpt();
    }
}

/// Print `message` and end the run as failed.
// The checks image reports its failures through its checks' lines instead.
#[allow(dead_code)]
pub fn fail(message: &str) -> ! {
    hprintln!("{}", message);
    exit(false)
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    hprintln!("panic: {}", info);
    exit(false)
}
