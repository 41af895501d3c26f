#!/usr/bin/env bash
# cargo's runner for thumbv7em-none-eabihf (.cargo/config.toml): the image
# in QEMU's mps2-an386 (Cortex-M4F with its FPU), semihosting for the output
# and the exit status. A test image (cargo puts it under deps/) logs defmt
# frames: they are decoded with defmt-print when it is installed.
set -uo pipefail
elf="$1"
shift
qemu=(qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none
    -serial none -semihosting-config enable=on,target=native -kernel "$elf" "$@")
PATH="$PATH:${CARGO_HOME:-$HOME/.cargo}/bin"
case "$elf" in
*/deps/*)
    if command -v defmt-print > /dev/null; then
        "${qemu[@]}" | defmt-print -e "$elf"
        exit "${PIPESTATUS[0]}"
    fi
    ;;
esac
exec "${qemu[@]}"
