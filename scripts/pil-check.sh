#!/usr/bin/env bash
# The PIL check of CI: the tables and the SIL campaign of
# scripts/sil-check.sh (out/sil-check/, which must have run) re-taken on
# the firmware in QEMU (mps2-an386, Cortex-M4F): `hil-sim pil` starts QEMU
# with the `pil` firmware, uploads the tables over its UART (QEMU's
# -serial on a local TCP socket) with the uplink protocol, dumps them back,
# checks that a corrupted upload is refused, then asks the firmware for
# the decisions of the first --samples SIL samples (default 30: about 60
# decisions) and the fault decisions; any decision that is not bit for bit
# the SIL's and the native flight core's fails the run. Files in
# out/pil-check/. Needs qemu-system-arm.
set -euo pipefail
cd "$(dirname "$0")/.."
samples="${1:-30}"
sil=out/sil-check
if [ ! -f "$sil/sil/samples.jsonl" ]; then
    echo "no SIL campaign in $sil: run scripts/sil-check.sh first" >&2
    exit 1
fi
(cd hil-sim/firmware && cargo build --release --quiet --bin pil)
cargo build --release --quiet -p hil-sim
bin="${CARGO_TARGET_DIR:-target}/release"
elf="${CARGO_TARGET_DIR:-hil-sim/firmware/target}/thumbv7em-none-eabihf/release/pil"
"$bin/hil-sim" pil --tables "$sil/tables" --sil "$sil/sil" --samples "$samples" \
    --qemu "$elf" --quiet --out out/pil-check
