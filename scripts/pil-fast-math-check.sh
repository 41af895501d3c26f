#!/usr/bin/env bash
# The `fast-math` flight core in the loop: with fsw-core's feature
# `fast-math` (micromath's sqrt, ln and cos, their error added to the
# margins) the decisions no longer match a default build's, so the PIL
# compares the firmware built with the feature against a SIL built with it:
# the tables of scripts/sil-check.sh (out/sil-check/, which must have run),
# a short SIL campaign with the fast-math hil-sim, then `hil-sim pil` (the
# fast-math native flight core too) on the fast-math firmware in QEMU. Any
# decision not bit for bit the SIL's fails. Also counts how many decisions
# differ from the default build's SIL (the feature is in effect). Files in
# out/pil-fast-math/. Needs qemu-system-arm.
set -euo pipefail
cd "$(dirname "$0")/.."
samples="${1:-30}"
sil=out/sil-check
out=out/pil-fast-math
if [ ! -f "$sil/sil/samples.jsonl" ]; then
    echo "no SIL campaign in $sil: run scripts/sil-check.sh first" >&2
    exit 1
fi
host_target="${CARGO_TARGET_DIR:-target}/fast-math"
firmware_target="$(pwd)/hil-sim/firmware/target/fast-math"
CARGO_TARGET_DIR="$host_target" cargo build --release --quiet -p hil-sim --features fsw-core/fast-math
(cd hil-sim/firmware && CARGO_TARGET_DIR="$firmware_target" cargo build --release --quiet --bin pil --features fast-math)
hil_sim="$host_target/release/hil-sim"
elf="$firmware_target/thumbv7em-none-eabihf/release/pil"
rm -rf "$out"
mkdir -p "$out"
"$hil_sim" sil --scenario hil-sim/scenarios/sil-small.toml --tables "$sil/tables" \
    --design "$sil/design/design.json" --samples "$samples" --quiet --out "$out/sil"
"$hil_sim" pil --tables "$sil/tables" --sil "$out/sil" --samples "$samples" \
    --qemu "$elf" --quiet --out "$out/pil"
# The same samples' decisions of the default build (the first lines of the
# SIL check's records, which hold more samples).
differ=$(python3 - "$sil/sil/samples.jsonl" "$out/sil/samples.jsonl" <<'PY'
import json, sys
default = [json.loads(l) for l in open(sys.argv[1])]
fast = [json.loads(l) for l in open(sys.argv[2])]
key = lambda r: (r.get("surface"), r.get("index"))
by_key = {key(r): r for r in default}
count = sum(1 for r in fast if key(r) in by_key and r != by_key[key(r)])
print(f"{count} of {len(fast)}")
PY
)
echo "fast-math PIL: every decision bit for bit the fast-math SIL's; $differ sample records differ from the default build's"
