//! Processor in the loop: the flight core on the target (QEMU
//! `mps2-an386`) serving the uplink protocol on UART0 (CMSDK APB UART at
//! 0x4000_4000, QEMU's first `-serial`). Every zero-terminated frame that
//! arrives goes to `fsw_core::link::handle_frame` and its reply goes back;
//! an over-long frame is answered with `FrameRejected(TooLong)` once its
//! terminator arrives. An activation is written to the table storage
//! (`fsw_core::nv`, here in RAM) before it is acknowledged. It runs until
//! QEMU stops; `hil-sim pil` drives it.

#![no_std]
#![no_main]

mod exit;

use cortex_m_rt::entry;
// The defmt global logger: frames over semihosting to QEMU's standard
// output, decoded on the host with `defmt-print -e ELF`.
use defmt_semihosting as _;
use fsw_core::DecisionWorkspace;
use fsw_core::link::{
    FrameError, MAX_FRAME_LEN, Telemetry, decode_frame, encode_frame, handle_frame,
};
use fsw_core::nv::{NvLayout, RamStorage};
use fsw_core::store::TableStore;

/// The store over the table storage (opened at boot, by `boot`).
static mut STORE: core::mem::MaybeUninit<Store> = core::mem::MaybeUninit::uninit();
/// The frame being received, the reply, and the copy the log decodes:
/// statics, not on the stack (whose budget is 8 KiB).
static mut FRAME: [u8; MAX_FRAME_LEN] = [0; MAX_FRAME_LEN];
static mut REPLY: [u8; MAX_FRAME_LEN] = [0; MAX_FRAME_LEN];
static mut COPY: [u8; MAX_FRAME_LEN] = [0; MAX_FRAME_LEN];
/// The store of the PIL firmware.
type Store = TableStore<RamStorage<&'static mut [u8]>>;
/// The decisions' working memory.
static mut WORKSPACE: DecisionWorkspace = DecisionWorkspace::new();
/// Page size of the table storage (a flash sector of the reference class).
const NV_PAGE_LEN: usize = 2048;
/// The tables' non-volatile storage (QEMU's mps2-an386 has no flash
/// controller: its code memory is writable, and the budget profile puts
/// this in the flash region's `.nv`; the default profile in RAM):
/// activations are written here before they are acknowledged, and a boot
/// restores from it.
#[cfg_attr(feature = "budget", unsafe(link_section = ".nv"))]
static mut NV: Nv = Nv([0; NV_LEN]);
/// Bytes of the table storage.
const NV_LEN: usize = NvLayout::new(NV_PAGE_LEN).total_len();
/// The table storage's bytes, on a 4-byte boundary (the surrogates'
/// coefficients are read in place as `f32`).
#[repr(C, align(4))]
struct Nv([u8; NV_LEN]);

/// The CMSDK APB UART: DATA, STATE (bit 0 transmit buffer full, bit 1
/// receive buffer full), CTRL (bit 0 transmit, bit 1 receive enable),
/// BAUDDIV.
struct Uart {
    base: usize,
}

impl Uart {
    const DATA: usize = 0x00;
    const STATE: usize = 0x04;
    const CTRL: usize = 0x08;
    const BAUDDIV: usize = 0x10;
    const TX_FULL: u32 = 1 << 0;
    const RX_FULL: u32 = 1 << 1;

    /// UART0 of mps2-an386, enabled (the divider is the smallest the
    /// peripheral accepts; QEMU does not pace the bytes by it).
    fn uart0() -> Uart {
        let uart = Uart { base: 0x4000_4000 };
        uart.write(Self::BAUDDIV, 16);
        uart.write(Self::CTRL, 0b11);
        uart
    }

    fn read(&self, offset: usize) -> u32 {
        // SAFETY: a device register of the UART, 4-byte aligned.
        unsafe { core::ptr::read_volatile((self.base + offset) as *const u32) }
    }

    fn write(&self, offset: usize, value: u32) {
        // SAFETY: as for `read`.
        unsafe { core::ptr::write_volatile((self.base + offset) as *mut u32, value) }
    }

    fn receive(&self) -> u8 {
        while self.read(Self::STATE) & Self::RX_FULL == 0 {}
        (self.read(Self::DATA) & 0xff) as u8
    }

    fn send(&self, bytes: &[u8]) {
        for &byte in bytes {
            while self.read(Self::STATE) & Self::TX_FULL != 0 {}
            self.write(Self::DATA, u32::from(byte));
        }
    }
}

/// The word the free RAM below the stack is painted with at boot.
const STACK_PAINT: u32 = 0x5A5A_A5A5;

unsafe extern "C" {
    /// Start of the RAM above the static data (cortex-m-rt).
    static mut __sheap: u32;
    /// The initial stack pointer: the top of RAM (cortex-m-rt).
    static _stack_start: u32;
}

/// Paint the RAM between the static data and the stack (less a margin for
/// this function's own frame), so that [`stack_used`] can tell how deep
/// the stack has ever grown.
#[inline(never)]
fn paint_stack() {
    let stack_pointer = cortex_m::register::msp::read() as usize;
    // SAFETY: the words from the end of the static data up to 256 bytes
    // below this frame are unused RAM (nothing lives there before the
    // stack grows into it); written once, at boot.
    unsafe {
        let mut word = core::ptr::addr_of_mut!(__sheap);
        while (word as usize) + 256 < stack_pointer {
            core::ptr::write_volatile(word, STACK_PAINT);
            word = word.add(1);
        }
    }
}

/// The deepest the stack has grown since boot, in bytes: from the top of
/// RAM down to the lowest word no longer painted.
fn stack_used() -> u32 {
    // SAFETY: reads of the painted region, from its start upwards, within
    // RAM (it ends at the stack's top).
    unsafe {
        let top = core::ptr::addr_of!(_stack_start) as usize;
        let mut word = core::ptr::addr_of!(__sheap);
        while (word as usize) < top && core::ptr::read_volatile(word) == STACK_PAINT {
            word = word.add(1);
        }
        (top - word as usize) as u32
    }
}

/// One defmt line per reply: every decision in full (with the deepest
/// stack so far), the rest by kind.
fn log_reply(frame: &mut [u8]) {
    match decode_frame::<Telemetry<'_>>(frame) {
        Ok(Telemetry::Decision(decision)) => {
            defmt::info!("decision {} stack {=u32} B", decision, stack_used())
        }
        Ok(Telemetry::Nak(error)) => defmt::warn!("refused: {}", error),
        Ok(Telemetry::FrameRejected(error)) => defmt::warn!("frame rejected: {}", error),
        Ok(Telemetry::Committed(_)) => {
            defmt::info!("table committed, stack {=u32} B", stack_used())
        }
        Ok(_) => defmt::debug!("acknowledged"),
        Err(error) => defmt::error!("reply does not decode: {}", error),
    }
}

/// Open the table storage into `place` (what a reset finds: nothing at
/// power-on in the emulator); out of line, so that the opening's frame is
/// not part of the main loop's.
#[inline(never)]
fn boot(
    place: &'static mut core::mem::MaybeUninit<Store>,
    nv: &'static mut [u8],
) -> &'static mut Store {
    match TableStore::open(RamStorage::new(nv, NV_PAGE_LEN)) {
        Ok((store, report)) => {
            let active = report
                .iter()
                .filter(|(_, outcome)| matches!(outcome, fsw_core::nv::Restored::Loaded { .. }))
                .count();
            let store = place.write(store);
            defmt::info!(
                "boot: {=usize} tables restored from the table storage, stack {=u32} B",
                active,
                stack_used()
            );
            store
        }
        Err(error) => {
            defmt::error!("boot: the table storage: {}", error);
            exit::fail("the table storage does not open");
        }
    }
}

/// One frame to the flight core; out of line (its frame is not the main
/// loop's).
#[inline(never)]
fn serve(
    store: &mut Store,
    workspace: &mut DecisionWorkspace,
    body: &mut [u8],
    reply: &mut [u8],
) -> Result<usize, FrameError> {
    handle_frame(store, workspace, body, reply)
}

#[entry]
fn main() -> ! {
    paint_stack();
    // SAFETY: each static taken once, here; no interrupts, one thread.
    #[allow(static_mut_refs)]
    let (workspace, nv, place) = unsafe { (&mut WORKSPACE, &mut NV.0, &mut STORE) };
    // SAFETY: as above.
    #[allow(static_mut_refs)]
    let (frame, reply, copy) = unsafe { (&mut FRAME, &mut REPLY, &mut COPY) };
    let store = boot(place, nv);
    let uart = Uart::uart0();
    let mut len = 0usize;
    let mut overflow = false;
    loop {
        let byte = uart.receive();
        if byte != 0 {
            match frame.get_mut(len) {
                Some(slot) if !overflow => {
                    *slot = byte;
                    len += 1;
                }
                _ => overflow = true,
            }
            continue;
        }
        let answer = if overflow {
            encode_frame(&Telemetry::FrameRejected(FrameError::TooLong), reply)
        } else if len == 0 {
            // An empty frame (a lone terminator): nothing to answer.
            continue;
        } else {
            match frame.get_mut(..=len) {
                Some(body) => {
                    if let Some(last) = body.last_mut() {
                        *last = 0;
                    }
                    serve(store, workspace, body, reply)
                }
                None => encode_frame(&Telemetry::FrameRejected(FrameError::TooLong), reply),
            }
        };
        if let Ok(n) = answer {
            // Logged before it is sent, so that the log is complete when the
            // ground has the reply (decoding works in place: on a copy).
            if let (Some(target), Some(source)) = (copy.get_mut(..n), reply.get(..n)) {
                target.copy_from_slice(source);
                log_reply(target);
            }
            uart.send(reply.get(..n).unwrap_or(&[]));
        }
        len = 0;
        overflow = false;
    }
}
