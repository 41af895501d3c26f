//! A minimal `thumbv7em-none-eabihf` image that links the whole flight core
//! (the link handler reaches the store, every table decoder, the dump
//! encoder, the table storage and the decision), so that its section sizes measure the flight
//! core's code size and static RAM:
//!
//! ```text
//! cargo build -p fsw-core --bin size_probe --features size-probe \
//!     --release --target thumbv7em-none-eabihf
//! ```
//!
//! It is a measuring instrument, not firmware: it has no vector table and
//! reads its "frames" from an optimisation barrier rather than a UART. Built
//! for a hosted target it says so and prints the table storage's size.
#![cfg_attr(target_os = "none", no_std, no_main)]
// The entry point needs `no_mangle` and the store a `static mut`; both are
// confined to this file.
#![allow(unsafe_code)]

#[cfg(not(target_os = "none"))]
fn main() {
    println!(
        "size_probe measures the flight core on the target: build it with \
         --target thumbv7em-none-eabihf (see scripts/flight-size.sh)"
    );
    // The one figure that needs no target: the table storage's layout.
    println!(
        "nv layout {} bytes (2 KiB pages)",
        fsw_core::nv::NvLayout::new(2048).total_len()
    );
}

#[cfg(target_os = "none")]
use core::hint::black_box;
#[cfg(target_os = "none")]
use fsw_core::link::{MAX_FRAME_LEN, handle_frame_persisted};
#[cfg(target_os = "none")]
use fsw_core::nv::RamStorage;
#[cfg(target_os = "none")]
use fsw_core::{DecisionWorkspace, TableStore};

/// The table store, in `.bss`: its size is the store's static RAM.
#[cfg(target_os = "none")]
static mut STORE: TableStore = TableStore::new();
/// The decisions' workspace, in `.bss` too.
#[cfg(target_os = "none")]
static mut WORKSPACE: DecisionWorkspace = DecisionWorkspace::new();

#[cfg(target_os = "none")]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        core::hint::spin_loop();
    }
}

/// Entry point: feed frames to the link handler forever.
#[cfg(target_os = "none")]
#[unsafe(no_mangle)]
pub extern "C" fn _start() -> ! {
    // SAFETY: the only references to STORE and WORKSPACE, taken once, in a
    // single thread.
    let store = unsafe { &mut *core::ptr::addr_of_mut!(STORE) };
    let workspace = unsafe { &mut *core::ptr::addr_of_mut!(WORKSPACE) };
    // The table storage is flash on board (memory-mapped, not RAM): an
    // opaque empty window links the storage code without counting bytes.
    let mut storage = RamStorage::new(black_box(&mut []), 2048);
    let mut frame = [0u8; MAX_FRAME_LEN];
    let mut reply = [0u8; MAX_FRAME_LEN];
    loop {
        let result = handle_frame_persisted(
            store,
            workspace,
            &mut storage,
            black_box(&mut frame),
            &mut reply,
        );
        black_box((&reply, result.ok()));
    }
}
