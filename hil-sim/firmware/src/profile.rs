//! One decision, braking (1,024 samples) on the benchmark tables, between
//! two calls of a marker function, for `scripts/firmware-profile.sh`: QEMU
//! logs every translated block and every block it executes, and the script
//! sums the executed instructions per function between the markers.

#![no_std]
#![no_main]

mod exit;

use cortex_m_rt::entry;
use cortex_m_semihosting::hprintln;
use fsw_core::DecisionWorkspace;
use fsw_core::nv::{NvLayout, REFERENCE_PAGE_LEN, RamStorage};
use fsw_core::store::TableStore;
use tables::DecisionPoint;

static IMAGES: [&[u8]; 5] = [
    include_bytes!("../tables/surrogate_deployment.bin"),
    include_bytes!("../tables/surrogate_braking.bin"),
    include_bytes!("../tables/limits_deployment.bin"),
    include_bytes!("../tables/limits_braking.bin"),
    include_bytes!("../tables/settle_boundary.bin"),
];

/// Bytes of a table storage.
const NV_LEN: usize = NvLayout::new(REFERENCE_PAGE_LEN).total_len();

/// A table storage on a 4-byte boundary (RAM standing in for flash).
#[repr(C, align(4))]
struct Nv([u8; NV_LEN]);

static mut NV: Nv = Nv([0; NV_LEN]);
static mut WORKSPACE: DecisionWorkspace = DecisionWorkspace::new();

/// Where the profiled window opens and closes (its address is the mark).
#[inline(never)]
#[unsafe(no_mangle)]
pub extern "C" fn profile_mark(which: u32) {
    core::hint::black_box(which);
}

#[entry]
fn main() -> ! {
    // SAFETY: taken once, here; no interrupts, one thread.
    #[allow(static_mut_refs)]
    let (nv, workspace) = unsafe { (&mut NV.0, &mut WORKSPACE) };
    let Ok((mut store, _)) = TableStore::open(RamStorage::new(nv, REFERENCE_PAGE_LEN)) else {
        exit::fail("the table storage does not open");
    };
    for image in IMAGES {
        if store.install(image).is_err() {
            exit::fail("a benchmark table is refused");
        }
    }
    // The bench's navigated state: 37 % of each navigated input's range
    // (of the deployment surrogate, as the bench takes it).
    let mut navigated = [0.0f32; 3];
    match store.active_surrogate(DecisionPoint::Deployment) {
        Some(surrogate) => {
            for (value, spec) in navigated.iter_mut().zip(surrogate.inputs.iter()) {
                *value = spec.lo + 0.37 * (spec.hi - spec.lo);
            }
        }
        None => exit::fail("no deployment surrogate"),
    }
    profile_mark(1);
    let decision = fsw_core::decide(
        core::hint::black_box(&store),
        workspace,
        DecisionPoint::Braking,
        core::hint::black_box(&navigated),
    );
    profile_mark(2);
    hprintln!("decision: go {}", decision.go);
    exit::exit(true)
}
