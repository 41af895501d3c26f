#!/usr/bin/env bash
# Instruction counts of the flight core on the target: the firmware's bench
# image (hil-sim/firmware/src/bench.rs) in QEMU mps2-an386 (Cortex-M4F)
# with -icount shift=0, SysTick calibrated on a loop of known length, on
# the 715-term benchmark tables (hil-sim/firmware/tables/); then the static
# RAM of the firmware image. Budgets are those of the reference processor
# (Cortex-M4F, 100 MHz, 128 KiB SRAM, 1 MiB flash; the flight core's share
# 64 KiB). Needs qemu-system-arm.
set -euo pipefail
cd "$(dirname "$0")/.."
(cd hil-sim/firmware && cargo build --release --quiet --bin bench --bin fsw-firmware --bin pil)
elf_dir="${CARGO_TARGET_DIR:-hil-sim/firmware/target}/thumbv7em-none-eabihf/release"
raw=$(timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
    -monitor none -serial none -semihosting-config enable=on,target=native \
    -icount shift=0 -kernel "$elf_dir/bench")
echo "$raw" | grep -v '^|'
thousands() { echo "$1" | sed ':a;s/\B[0-9]\{3\}\>/,&/;ta'; }
budget() {
    case "$1" in
        *EvaluationPlan::evaluate*) echo "≤ 11,440 (2 × one multiply-add per term per output)" ;;
        *evaluate*) echo "—" ;;
        *moments*) echo "—" ;;
        *eigenvalue*) echo "—" ;;
        *deployment*) echo "≤ 1 M" ;;
        *braking*) echo "≤ 2 M" ;;
        *"load at boot"*) echo "≤ 1 M" ;;
        *) echo "" ;;
    esac
}
echo
echo "| what | instructions | budget |"
echo "|---|---:|---:|"
echo "$raw" | grep '^|' | while IFS='|' read -r _ what count _; do
    what=$(echo "$what" | sed 's/^ *//; s/ *$//')
    count=$(echo "$count" | tr -d ' ')
    printf '| %s | %s | %s |\n' "$what" "$(thousands "$count")" "$(budget "$what")"
done
# The same decisions with fsw-core's `fast-math` (micromath's sqrt, ln,
# cos; their error added to the margins).
fast_target="$(pwd)/hil-sim/firmware/target/fast-math"
(cd hil-sim/firmware && CARGO_TARGET_DIR="$fast_target" cargo build --release --quiet --bin bench --features fast-math)
fast=$(timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
    -monitor none -serial none -semihosting-config enable=on,target=native \
    -icount shift=0 -kernel "$fast_target/thumbv7em-none-eabihf/release/bench")
echo "$fast" | grep '^| decide' | while IFS='|' read -r _ what count _; do
    what=$(echo "$what" | sed 's/^ *//; s/ *$//')
    count=$(echo "$count" | tr -d ' ')
    printf '| %s, with fast-math | %s | %s |\n' "$what" "$(thousands "$count")" "$(budget "$what")"
done
sysroot=$(rustc --print sysroot)
llvm_size=$(find "$sysroot" -name llvm-size -type f | head -n 1)
if [ -n "$llvm_size" ]; then
    # The PIL firmware: the flight core, its UART loop and the table
    # storage, which is flash on board (the NV symbol) and not counted.
    pil_elf="$elf_dir/pil"
    bss=$("$llvm_size" -A "$pil_elf" | awk '$1 == ".bss" {print $2}')
    data=$("$llvm_size" -A "$pil_elf" | awk '$1 == ".data" {print $2}')
    nv=$("$(dirname "$llvm_size")/llvm-nm" -S -C --radix=d "$pil_elf" | awk '$4 ~ /^pil::NV(::h[0-9a-f]+)?$/ {print $2 + 0}')
    printf '| static RAM of the flight core (PIL firmware .bss + .data without the table storage: the store and the decision workspace) | %s B | ≤ 65,536 B for the flight core, stack ≤ 8 KiB |\n' \
        "$(thousands $((bss + data - ${nv:-0})))"
fi
# The budget profile (hil-sim/firmware/memory-budget.x: 64 KiB of RAM,
# the tables in flash): does the flight core's PIL firmware link in it?
if budget_log=$(cd hil-sim/firmware && cargo build --release --quiet --bin pil --features budget 2>&1); then
    echo "| the PIL firmware in the budget profile (64 KiB RAM) | links | must link |"
else
    over=$(echo "$budget_log" | grep -o "overflowed by [0-9]* bytes" | head -n 1)
    echo "| the PIL firmware in the budget profile (64 KiB RAM) | does not link: RAM ${over:-overflowed} | must link |"
fi
# Leave the default profile's images in place for the other scripts.
(cd hil-sim/firmware && cargo build --release --quiet --bin pil)
if ! echo "$raw" | grep -q "bench done: 0 failures" || ! echo "$fast" | grep -q "bench done: 0 failures"; then
    echo "the bench reported failures" >&2
    exit 1
fi
