//! The host reference of the firmware's on-target checks: the same
//! source (`hil-sim/firmware/src/checks.rs`) run natively, printing the
//! same lines (`scripts/firmware-check.sh` compares the two outputs); with
//! `--expected`, each section's fingerprint, the file the on-target test
//! suite compares with (`hil-sim/firmware/tests/expected.txt`).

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
    let mut scratch = fsw_core::nv::HostMemory::erased(checks::SCRATCH_LEN);
    let Some(mut state) =
        checks::State::new(nv.as_mut(), &mut workspace, &mut plan, scratch.as_mut())
    else {
        eprintln!("the table storage does not open");
        return std::process::ExitCode::FAILURE;
    };
    if std::env::args().nth(1).as_deref() == Some("--expected") {
        // One line per section: what the on-target tests compare with.
        let mut failures = 0;
        for (name, _) in checks::SECTIONS {
            let Some((print, failed)) = checks::fingerprint(name, &mut state) else {
                continue;
            };
            println!("{name} {:08x} {}", print.crc(), print.lines);
            failures += failed;
        }
        return if failures == 0 {
            std::process::ExitCode::SUCCESS
        } else {
            std::process::ExitCode::FAILURE
        };
    }
    let failures = checks::run(&mut text, &mut state);
    print!("{text}");
    if failures == 0 {
        std::process::ExitCode::SUCCESS
    } else {
        std::process::ExitCode::FAILURE
    }
}
