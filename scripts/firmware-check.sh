#!/usr/bin/env bash
# The flight core on the target: builds the firmware (hil-sim/firmware,
# thumbv7em-none-eabihf), runs its on-target checks in QEMU (mps2-an386,
# Cortex-M4F), runs the same checks natively (hil-sim's firmware-reference)
# and requires the two outputs to be identical line for line (every f32
# printed as its bit pattern). Needs qemu-system-arm.
set -euo pipefail
cd "$(dirname "$0")/.."
out=out/firmware-check
mkdir -p "$out"
(cd hil-sim/firmware && cargo build --release --quiet)
(cd hil-sim/firmware && timeout 120 cargo run --release --quiet) > "$out/target.txt"
cargo run --release --quiet -p hil-sim --bin firmware-reference > "$out/host.txt"
if diff -u "$out/host.txt" "$out/target.txt"; then
    echo "firmware checks: $(wc -l < "$out/target.txt") lines identical on the target (QEMU mps2-an386) and the host"
else
    echo "firmware checks: the target and the host differ" >&2
    exit 1
fi
