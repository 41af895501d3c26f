#!/usr/bin/env bash
# The PIL check of CI: the tables and the SIL campaign of
# scripts/sil-check.sh (out/sil-check/, which must have run) re-taken on
# the firmware in QEMU (mps2-an386, Cortex-M4F): `hil-sim pil` starts QEMU
# with the `pil` firmware, uploads the tables over its UART (QEMU's
# -serial on a local TCP socket) with the uplink protocol, dumps them back,
# checks that a corrupted upload is refused, then asks the firmware for
# the decisions of the first --samples SIL samples (default 30: about 60
# decisions) and the fault decisions; any decision that is not bit for bit
# the SIL's and the native flight core's fails the run. The firmware is
# built in the budget memory profile (hil-sim/firmware/memory-budget.x:
# 64 KiB of RAM, the tables in the flash region), so the campaign runs in
# the reference processor's memory. The firmware's defmt log (semihosting)
# is decoded with defmt-print and must hold every decision, each with the
# deepest the stack has grown (painted RAM), which must stay within its
# 8 KiB budget. Files in
# out/pil-check/. Needs qemu-system-arm (and defmt-print for the log).
set -euo pipefail
cd "$(dirname "$0")/.."
PATH="$PATH:${CARGO_HOME:-$HOME/.cargo}/bin"
samples="${1:-30}"
sil=out/sil-check
if [ ! -f "$sil/sil/samples.jsonl" ]; then
    echo "no SIL campaign in $sil: run scripts/sil-check.sh first" >&2
    exit 1
fi
budget_target="$(pwd)/hil-sim/firmware/target/budget"
(cd hil-sim/firmware && CARGO_TARGET_DIR="$budget_target" cargo build --release --quiet --bin pil --features budget)
cargo build --release --quiet -p hil-sim
bin="${CARGO_TARGET_DIR:-target}/release"
elf="$budget_target/thumbv7em-none-eabihf/release/pil"
"$bin/hil-sim" pil --tables "$sil/tables" --sil "$sil/sil" --samples "$samples" \
    --qemu "$elf" --firmware-log out/pil-check/firmware.defmt --quiet --out out/pil-check
# The firmware's defmt log, decoded: one line per decision it took.
if command -v defmt-print > /dev/null; then
    defmt-print -e "$elf" < out/pil-check/firmware.defmt > out/pil-check/firmware.log
    logged=$(grep -c "INFO  decision" out/pil-check/firmware.log || true)
    decisions=$(sed -n 's/.*"decisions": \([0-9]*\).*/\1/p' out/pil-check/pil.json)
    if [ "$logged" != "$decisions" ]; then
        echo "the firmware's defmt log has $logged decisions, the run $decisions" >&2
        exit 1
    fi
    stack=$(sed -n 's/.* stack \([0-9]*\) B$/\1/p' out/pil-check/firmware.log | sort -n | tail -n 1)
    sysroot=$(rustc --print sysroot)
    llvm_size=$(find "$sysroot" -name llvm-size -type f | head -n 1)
    static=$("$llvm_size" -A "$elf" | awk '$1 == ".bss" || $1 == ".data" || $1 == ".uninit" {s += $2} END {print s}')
    echo "firmware defmt log: $logged decisions logged (out/pil-check/firmware.log)"
    echo "RAM in the budget profile: $static B static + ${stack:-?} B deepest stack = $((static + ${stack:-0})) B of 65,536 (stack budget 8,192 B)"
    if [ -z "$stack" ] || [ "$stack" -gt 8192 ]; then
        echo "the firmware's stack grew to ${stack:-?} bytes, beyond its 8 KiB budget" >&2
        exit 1
    fi
else
    echo "defmt-print not installed: the firmware's log is left encoded in out/pil-check/firmware.defmt"
fi
