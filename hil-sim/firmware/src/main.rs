//! The flight core on the target (QEMU `mps2-an386`, Cortex-M4F with its
//! FPU): the on-target checks of [`checks`] over semihosting, the exit
//! status 0 when every one passed. `cargo run --release` in this crate
//! runs it in QEMU.

#![no_std]
#![no_main]

mod checks;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio, hprintln};
use fsw_core::DecisionWorkspace;
use fsw_core::store::TableStore;

/// The table store: all zero bytes when empty, so it lives in `.bss`.
static mut STORE: TableStore = TableStore::new();
/// The decisions' working memory.
static mut WORKSPACE: DecisionWorkspace = DecisionWorkspace::new();
/// The table storage of the checks (RAM standing in for flash).
static mut NV: [u8; checks::NV_LEN] = [0; checks::NV_LEN];

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    hprintln!("panic: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::bkpt();
    }
}

/// Semihosting standard output as a `core::fmt::Write`.
struct HostOut(hio::HostStream);

impl core::fmt::Write for HostOut {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        self.0.write_all(s.as_bytes()).map_err(|_| core::fmt::Error)
    }
}

#[entry]
fn main() -> ! {
    // SAFETY: the store is taken once, here, before anything else runs;
    // there are no interrupts and no other threads.
    #[allow(static_mut_refs)]
    let store: &mut TableStore = unsafe { &mut STORE };
    // SAFETY: as for the store.
    #[allow(static_mut_refs)]
    let workspace: &mut DecisionWorkspace = unsafe { &mut WORKSPACE };
    // SAFETY: as for the store.
    #[allow(static_mut_refs)]
    let nv: &mut [u8] = unsafe { &mut NV };
    let failures = match hio::hstdout() {
        Ok(stream) => checks::run(&mut HostOut(stream), store, workspace, nv),
        Err(()) => 1,
    };
    debug::exit(if failures == 0 {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::bkpt();
    }
}
