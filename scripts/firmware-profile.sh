#!/usr/bin/env bash
# Where a braking decision's instructions go, per function: the firmware's
# `profile` image (hil-sim/firmware/src/profile.rs: one decision, 1,024
# samples, on the benchmark tables, between two calls of `profile_mark`) in
# QEMU mps2-an386 with every translated and every executed block logged
# (`-d in_asm,exec,nochain`), summed per function by
# scripts/firmware-profile.py. The total is within a few thousand
# instructions of scripts/firmware-bench.sh's (each image is optimised on its
# own, and the bench's SysTick reading is calibrated). Functions are as
# linked: LTO inlines the conditioning, the moments and the sample loop into
# `evaluate_decision`, the samples' kernel stays `DecisionWorkspace::sum`
# (docs/decisions.md has the parts measured one by one). Needs
# qemu-system-arm and python3; the log (about 250 MB) is removed after.
set -euo pipefail
cd "$(dirname "$0")/.."
(cd hil-sim/firmware && cargo build --release --quiet --bin profile)
elf="${CARGO_TARGET_DIR:-hil-sim/firmware/target}/thumbv7em-none-eabihf/release/profile"
log=$(mktemp /tmp/firmware-profile.XXXXXX)
trap 'rm -f "$log"' EXIT
timeout 300 qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic \
    -monitor none -serial none -semihosting-config enable=on,target=native \
    -icount shift=0 -d in_asm,exec,nochain -D "$log" -kernel "$elf"
sysroot=$(rustc --print sysroot)
llvm_nm=$(find "$sysroot" -name llvm-nm -type f | head -n 1)
python3 scripts/firmware-profile.py "$log" "$elf" "$llvm_nm" profile_mark
