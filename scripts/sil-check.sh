#!/usr/bin/env bash
# The SIL check of CI: a small point design in the precise-navigation
# scenario (hil-sim/scenarios/sil-small.toml), a coarse γ̃ map for the
# settle boundaries, flight tables built from them with small dispersions
# (so that the level-2 surrogates are accurate enough to say GO), and a
# reduced SIL campaign (--samples per surface model, default 170: about
# 500 decisions per decision point) with --check: no GO under the fault
# cases, every false-GO rate's 95 % upper bound at most 1 − the required
# settle probability (0.9 here, so 0.1: a GO promises at least that
# probability of settling), every surrogate error within its table bound.
# The same campaign is then run as 3 shards and merged (`ground merge`),
# which must give the single run's files byte for byte. Files in
# out/sil-check/.
set -euo pipefail
cd "$(dirname "$0")/.."
samples="${1:-170}"
out=out/sil-check
scenario=hil-sim/scenarios/sil-small.toml
export SOURCE_DATE_EPOCH=1790000000
cargo build --release --quiet -p ground -p hil-sim
bin="${CARGO_TARGET_DIR:-target}/release"
ground="$bin/ground"
rm -rf "$out"
mkdir -p "$out"
echo "== point design ($scenario)"
"$ground" design point --scenario "$scenario" --quiet --out "$out/design" > "$out/design.log"
echo "== coarse γ̃ map (settle boundaries)"
"$ground" gamma-map --scenario "$scenario" --speed-min-cm-s 2 --speed-max-cm-s 12 \
    --speed-step-cm-s 2 --angle-max-deg 80 --angle-step-deg 20 --level 1 \
    --check-cells 2:0 --check-samples 4 --quiet --out "$out/map" > "$out/map.log"
echo "== flight tables"
"$ground" tables build --scenario "$scenario" --design "$out/design/design.json" \
    --map "$out/map" --position-3sigma-m 1 --magnitude-3sigma-percent 0.1 \
    --pointing-3sigma-deg 0.05 --max-mean-impact-angle-deg 32 \
    --min-settle-probability 0.9 --quiet \
    --out "$out/tables" > "$out/tables.log"
"$ground" tables show "$out/tables/surrogate_braking.bin"
echo "== SIL campaign with --check ($samples samples per surface model)"
"$bin/hil-sim" sil --scenario "$scenario" --tables "$out/tables" \
    --design "$out/design/design.json" --samples "$samples" --quiet --check \
    --out "$out/sil"
echo "== the same campaign as 3 shards (--shard K/3) merged by ground merge: byte for byte the single run"
for k in 0 1 2; do
    "$bin/hil-sim" sil --scenario "$scenario" --tables "$out/tables" \
        --design "$out/design/design.json" --samples "$samples" --quiet --check \
        --shard "$k/3" --out "$out/sil-shards/$k" | tail -n 1
done
"$ground" merge --out "$out/sil-merged" "$out"/sil-shards/{0,1,2} > "$out/sil-merged.log"
for file in "$out"/sil/*; do
    cmp "$file" "$out/sil-merged/$(basename "$file")"
done
echo "merged SIL identical to the single run: $(ls "$out/sil" | wc -l) files"
echo "== a merge into one of its own shards, or over a finished campaign, is refused and changes nothing"
before="$(cat "$out"/sil-shards/0/* | sha256sum)"
if "$bin/hil-sim" merge --out "$out/sil-shards/0" "$out"/sil-shards/{0,1,2} 2> "$out/merge-refused.log"; then
    echo "FAIL: hil-sim merge wrote into its own shard"; exit 1
fi
grep -q "is the directory of a shard" "$out/merge-refused.log" || { cat "$out/merge-refused.log"; exit 1; }
[ "$(cat "$out"/sil-shards/0/* | sha256sum)" = "$before" ] || { echo "FAIL: the shard changed"; exit 1; }
if "$ground" merge --out "$out/sil" "$out"/sil-shards/{0,1,2} 2> "$out/merge-refused.log"; then
    echo "FAIL: ground merge replaced a finished campaign"; exit 1
fi
grep -q "holds a finished run" "$out/merge-refused.log" || { cat "$out/merge-refused.log"; exit 1; }
echo "refused: $(head -c 160 "$out/merge-refused.log")"
echo "== two campaigns (seeds 1 and 2) started together into one empty --out: exactly one runs, the other is refused"
mkdir -p "$out/race"
status=()
for seed in 1 2; do
    "$bin/hil-sim" sil --scenario "$scenario" --tables "$out/tables" \
        --design "$out/design/design.json" --samples 20 --seed "$seed" --quiet \
        --out "$out/race/sil" > "$out/race/seed-$seed.log" 2>&1 &
    status+=($!)
done
ok=0
for k in 0 1; do
    if wait "${status[$k]}"; then ok=$((ok + 1)); winner=$((k + 1)); fi
done
[ "$ok" = 1 ] || { echo "FAIL: $ok of the two concurrent campaigns succeeded"; exit 1; }
loser=$((3 - winner))
grep -q -E "in use by process|holds a finished run" "$out/race/seed-$loser.log" ||
    { echo "FAIL: the refused campaign does not say why:"; cat "$out/race/seed-$loser.log"; exit 1; }
grep -q "\"seed\": $winner" "$out/race/sil/spec.json" ||
    { echo "FAIL: the directory does not hold the campaign that succeeded"; exit 1; }
"$ground" tables show "$out/tables/limits_braking.bin" > /dev/null
echo "seed $winner ran, seed $loser was refused: $(head -c 120 "$out/race/seed-$loser.log")"
