//! The flight core on the target (QEMU `mps2-an386`, Cortex-M4F with its
//! FPU): the on-target checks of [`checks`] over semihosting, the exit
//! status 0 when every one passed. `cargo run --release` in this crate
//! runs it in QEMU.

#![no_std]
#![no_main]

mod checks;

mod exit;

use cortex_m_rt::entry;
use cortex_m_semihosting::hio;
use fsw_core::DecisionWorkspace;

/// The decisions' working memory.
static mut WORKSPACE: DecisionWorkspace = DecisionWorkspace::new();
/// The evaluation plan of the checks.
static mut PLAN: fsw_core::EvaluationPlan<f32> = fsw_core::EvaluationPlan::new();
/// The table storage of the checks (RAM standing in for flash), on a
/// 4-byte boundary.
#[repr(C, align(4))]
struct Nv<const N: usize>([u8; N]);
static mut NV: Nv<{ checks::NV_LEN }> = Nv([0; checks::NV_LEN]);
/// Scratch memory of the power-cut section (two storages).
static mut SCRATCH: Nv<{ checks::SCRATCH_LEN }> = Nv([0; checks::SCRATCH_LEN]);

/// Semihosting standard output as a `core::fmt::Write`.
struct HostOut(hio::HostStream);

impl core::fmt::Write for HostOut {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        self.0.write_all(s.as_bytes()).map_err(|_| core::fmt::Error)
    }
}

#[entry]
fn main() -> ! {
    // SAFETY: the workspace is taken once, here, before anything else
    // runs; there are no interrupts and no other threads.
    #[allow(static_mut_refs)]
    let workspace: &mut DecisionWorkspace = unsafe { &mut WORKSPACE };
    // SAFETY: as for the workspace.
    #[allow(static_mut_refs)]
    let nv: &mut [u8] = unsafe { &mut NV.0 };
    // SAFETY: as for the workspace.
    #[allow(static_mut_refs)]
    let plan: &mut fsw_core::EvaluationPlan<f32> = unsafe { &mut PLAN };
    // SAFETY: as for the workspace.
    #[allow(static_mut_refs)]
    let scratch: &mut [u8] = unsafe { &mut SCRATCH.0 };
    let failures = match (
        hio::hstdout(),
        checks::State::new(nv, workspace, plan, scratch),
    ) {
        (Ok(stream), Some(mut state)) => checks::run(&mut HostOut(stream), &mut state),
        _ => 1,
    };
    exit::exit(failures == 0)
}
