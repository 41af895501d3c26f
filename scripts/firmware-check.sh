#!/usr/bin/env bash
# The flight core on the target: builds the firmware (hil-sim/firmware,
# thumbv7em-none-eabihf), runs its on-target test suite in QEMU (mps2-an386,
# Cortex-M4F; defmt-test, one test per section of the checks, each against
# the host's fingerprint in hil-sim/firmware/tests/expected.txt), then the
# checks' image, whose lines must be identical to the same checks run
# natively (hil-sim's firmware-reference; every f32 printed as its bit
# pattern). Needs qemu-system-arm (and defmt-print to read the suite's log).
set -euo pipefail
cd "$(dirname "$0")/.."
out=out/firmware-check
mkdir -p "$out"
(cd hil-sim/firmware && cargo build --release --quiet)
echo "on-target test suite (defmt-test in QEMU):"
(cd hil-sim/firmware && timeout 300 cargo test --release --quiet --test on_target)
(cd hil-sim/firmware && timeout 120 cargo run --release --quiet) > "$out/target.txt"
cargo run --release --quiet -p hil-sim --bin firmware-reference > "$out/host.txt"
if diff -u "$out/host.txt" "$out/target.txt"; then
    echo "firmware checks: $(wc -l < "$out/target.txt") lines identical on the target (QEMU mps2-an386) and the host"
else
    echo "firmware checks: the target and the host differ" >&2
    exit 1
fi
