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
use fsw_core::link::{MAX_FRAME_LEN, handle_frame};
#[cfg(target_os = "none")]
use fsw_core::nv::RamStorage;
#[cfg(target_os = "none")]
use fsw_core::{DecisionWorkspace, TableStore};

/// The store over its storage, in `.bss`: its size is the store's static
/// RAM (the storage itself is flash on board, not counted).
#[cfg(target_os = "none")]
static mut STORE: core::mem::MaybeUninit<TableStore<RamStorage<&'static mut [u8]>>> =
    core::mem::MaybeUninit::uninit();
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

/// Entry point: open the storage, then feed frames to the link handler
/// forever.
#[cfg(target_os = "none")]
#[unsafe(no_mangle)]
pub extern "C" fn _start() -> ! {
    // SAFETY: the only references to STORE and WORKSPACE, taken once, in a
    // single thread.
    let store_place = unsafe { &mut *core::ptr::addr_of_mut!(STORE) };
    let workspace = unsafe { &mut *core::ptr::addr_of_mut!(WORKSPACE) };
    // The table storage is flash on board (memory-mapped, not RAM): an
    // opaque window links the storage code without counting bytes.
    let window: &'static mut [u8] = black_box(&mut []);
    let storage = RamStorage::new(window, 2048);
    let mut frame = [0u8; MAX_FRAME_LEN];
    let mut reply = [0u8; MAX_FRAME_LEN];
    if let Ok((store, _)) = TableStore::open(storage) {
        let store = store_place.write(store);
        loop {
            let result = handle_frame(store, workspace, black_box(&mut frame), &mut reply);
            black_box((&reply, result.ok()));
        }
    }
    loop {
        core::hint::spin_loop();
    }
}
