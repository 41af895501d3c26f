#!/usr/bin/env bash
# Cross-build the flight crates for the on-board target and print their code
# size and static RAM.
#
# Installs what it needs first: the pinned toolchain with the target and
# llvm-tools listed in rust-toolchain.toml (rustup does not add listed
# targets by itself).
set -euo pipefail
cd "$(dirname "$0")/.."

target=thumbv7em-none-eabihf
rustup toolchain install >/dev/null 2>&1 || rustup toolchain install
rustup target add "$target" >/dev/null
rustup component add llvm-tools >/dev/null

echo "== cross-building tables and fsw-core for $target (release, with and without defmt)"
cargo build --release --target "$target" -p tables -p fsw-core
cargo build --release --target "$target" -p tables -p fsw-core --features fsw-core/defmt
cargo build --release --target "$target" -p fsw-core --bin size_probe --features size-probe

sysroot=$(rustc --print sysroot)
llvm_size=$(find "$sysroot" -name llvm-size -type f | head -n 1)
probe=${CARGO_TARGET_DIR:-target}/$target/release/size_probe

echo
echo "== flight core linked into a minimal image ($probe)"
echo "   (link handler -> table store, every table decoder, dump encoder, table storage, decision)"
# Bytes of the table storage layout (two banks per slot, 2 KiB pages).
nv=$(cargo run -q -p fsw-core --bin size_probe --features size-probe | awk '/^nv layout/ {print $3}')
"$llvm_size" -A "$probe" | awk -v nv="${nv:-0}" '
  $1 ~ /^\.(text|rodata|data|bss|ARM\.exidx)$/ { printf "   %-12s %9d bytes\n", $1, $2; s[$1] = $2 }
  END {
    printf "   %-12s %9d bytes (.text + .rodata + .data + .ARM.exidx)\n", "flash", s[".text"] + s[".rodata"] + s[".data"] + s[".ARM.exidx"]
    printf "   %-12s %9d bytes (.data + .bss; the table store and the decision workspace)\n", "static RAM", s[".data"] + s[".bss"]
    flash = s[".text"] + s[".rodata"] + s[".data"] + s[".ARM.exidx"]; ram = s[".data"] + s[".bss"]
    print ""
    print "== against the reference processor (Cortex-M4F, 100 MHz, 128 KiB SRAM, 1 MiB flash;"
    print "   the flight core'"'"'s share of RAM 64 KiB, its tables in flash: fsw_core::nv, 2 KiB pages)"
    printf "   %-28s %9d of %9d bytes  %s\n", "code and constants (flash)", flash, 1048576 - nv, (flash <= 1048576 - nv) ? "within" : "OVER"
    printf "   %-28s %9d of %9d bytes  %s\n", "table storage (flash)", nv, 1048576, (nv <= 1048576) ? "within" : "OVER"
    printf "   %-28s %9d of %9d bytes  %s\n", "static RAM", ram, 65536, (ram <= 65536) ? "within" : "OVER (by " ram - 65536 " bytes)"
    # The store and the workspace start all zeros (.bss): an initialised
    # one would also take its size in flash and be copied at every boot.
    if (s[".data"] > 1024) { printf "   .data holds %d bytes: a static of the flight core is no longer zero-initialised\n", s[".data"]; exit 1 }
  }'
echo
echo "== largest flight-core symbols"
"$(dirname "$llvm_size")/llvm-nm" --size-sort -S -C --radix=d "$probe" | tail -n 8 |
  awk '{ name = $4; for (i = 5; i <= NF; i++) name = name " " $i; printf "   %8d  %s\n", $2, name }'
echo
echo "== largest stack frames (bytes reserved by one function's prologue; the"
echo "   deepest call chain adds a few such frames)"
"$(dirname "$llvm_size")/llvm-objdump" -d --no-show-raw-insn "$probe" |
  awk '/^[0-9a-f]+ <.*>:$/ { fn = $2; frame[fn] = 0 }
       /sub(\.w)?[ \t]+sp, (sp, )?#/ { n = $NF; sub(/^#/, "", n); frame[fn] += (n ~ /^0x/) ? hex(n) : n + 0 }
       function hex(s,   i, v, c) { v = 0; s = tolower(substr(s, 3)); for (i = 1; i <= length(s); i++) { c = index("0123456789abcdef", substr(s, i, 1)) - 1; v = v * 16 + c } return v }
       END { for (f in frame) if (frame[f] > 0) printf "%8d  %s\n", frame[f], f }' |
  sort -rn | head -n 5 | sed 's/^/   /; s/<//; s/>:$//'
