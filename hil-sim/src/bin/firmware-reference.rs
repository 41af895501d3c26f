//! The host reference of the firmware's on-target checks: the same
//! source (`hil-sim/firmware/src/checks.rs`) run natively, printing the
//! same lines; `scripts/firmware-check.sh` compares the two outputs.

#[path = "../../firmware/src/checks.rs"]
#[allow(clippy::indexing_slicing)]
mod checks;

fn main() -> std::process::ExitCode {
    let mut text = String::new();
    let mut workspace = Box::new(fsw_core::DecisionWorkspace::new());
    // All zero bytes, as the firmware's `.bss`; on a 4-byte boundary.
    let mut nv = fsw_core::nv::HostMemory::erased(checks::NV_LEN);
    nv.as_mut().fill(0);
    let mut plan = Box::new(fsw_core::EvaluationPlan::new());
    let failures = checks::run(&mut text, &mut workspace, &mut plan, nv.as_mut());
    print!("{text}");
    if failures == 0 {
        std::process::ExitCode::SUCCESS
    } else {
        std::process::ExitCode::FAILURE
    }
}
