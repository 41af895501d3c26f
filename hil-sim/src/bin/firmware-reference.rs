//! The host reference of the firmware's on-target checks: the same
//! source (`hil-sim/firmware/src/checks.rs`) run natively, printing the
//! same lines; `scripts/firmware-check.sh` compares the two outputs.

#[path = "../../firmware/src/checks.rs"]
#[allow(clippy::indexing_slicing)]
mod checks;

fn main() -> std::process::ExitCode {
    let mut store = Box::new(fsw_core::store::TableStore::new());
    let mut text = String::new();
    let mut workspace = Box::new(fsw_core::DecisionWorkspace::new());
    let mut nv = vec![0u8; checks::NV_LEN];
    let failures = checks::run(&mut text, &mut store, &mut workspace, &mut nv);
    print!("{text}");
    if failures == 0 {
        std::process::ExitCode::SUCCESS
    } else {
        std::process::ExitCode::FAILURE
    }
}
