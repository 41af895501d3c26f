//! The on-target tests (defmt-test, in QEMU: `cargo test --release` in
//! this crate): one test per section of the checks (`src/checks.rs`) —
//! table decoding and validation, the store's upload state machine, the
//! evaluator, evaluation plans (the Cortex-M4F kernel), the decisions, the table storage after a reset,
//! a power loss at every write of an upload — each required to pass and
//! to print exactly the host's lines (their CRC-32 and count, from
//! `tests/expected.txt`, written on the host by `cargo run -p hil-sim
//! --bin firmware-reference -- --expected`). For the lines themselves,
//! `scripts/firmware-check.sh` diffs the target's with the host's.

#![no_std]
#![no_main]

#[path = "../src/checks.rs"]
mod checks;

use defmt_semihosting as _;

/// The host's fingerprints.
const EXPECTED: &str = include_str!("expected.txt");

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    defmt::error!("{}", defmt::Display2Format(info));
    cortex_m_semihosting::debug::exit(cortex_m_semihosting::debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::bkpt();
    }
}

/// Section `name` on the target: no failed check, the host's lines.
fn check(name: &str, state: &mut checks::State<'static>) {
    let Some((print, failures)) = checks::fingerprint(name, state) else {
        defmt::panic!("no section {}", name);
    };
    defmt::assert_eq!(failures, 0, "section {} has failed checks", name);
    let Some((crc, lines)) = checks::expected_fingerprint(EXPECTED, name) else {
        defmt::panic!("tests/expected.txt has no section {}", name);
    };
    defmt::assert_eq!(
        (print.crc(), print.lines),
        (crc, lines),
        "section {} differs from the host (scripts/firmware-check.sh shows the lines)",
        name
    );
}

#[defmt_test::tests]
mod tests {
    use super::{check, checks};
    use fsw_core::{DecisionWorkspace, EvaluationPlan};

    #[repr(C, align(4))]
    struct Aligned<const N: usize>([u8; N]);
    static mut NV: Aligned<{ checks::NV_LEN }> = Aligned([0; checks::NV_LEN]);
    static mut SCRATCH: Aligned<{ checks::SCRATCH_LEN }> = Aligned([0; checks::SCRATCH_LEN]);
    static mut WORKSPACE: DecisionWorkspace = DecisionWorkspace::new();
    static mut PLAN: EvaluationPlan<f32> = EvaluationPlan::new();

    #[init]
    fn init() -> checks::State<'static> {
        // SAFETY: taken once, here, before any test; no interrupts, one
        // thread.
        #[allow(static_mut_refs)]
        let state =
            unsafe { checks::State::new(&mut NV.0, &mut WORKSPACE, &mut PLAN, &mut SCRATCH.0) };
        let Some(state) = state else {
            defmt::panic!("the table storage does not open");
        };
        state
    }

    #[test]
    fn tables(state: &mut checks::State<'static>) {
        check("tables", state);
    }

    #[test]
    fn evaluator(state: &mut checks::State<'static>) {
        check("evaluator", state);
    }

    #[test]
    fn plans(state: &mut checks::State<'static>) {
        check("plans", state);
    }

    #[test]
    fn decisions(state: &mut checks::State<'static>) {
        check("decisions", state);
    }

    #[test]
    fn bench(state: &mut checks::State<'static>) {
        check("bench", state);
    }

    #[test]
    fn storage(state: &mut checks::State<'static>) {
        check("storage", state);
    }

    #[test]
    fn power_cut(state: &mut checks::State<'static>) {
        check("power_cut", state);
    }
}
