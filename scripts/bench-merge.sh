#!/usr/bin/env bash
# Merge time against shard count: one Monte Carlo campaign (default 20,000
# samples, 12 h landings at 15 cm/s, 60°) computed as N shards for each N
# of the list, then `ground merge` timed. The merge reads N shard
# directories, checks them, concatenates and regenerates the figures; the
# figures are a constant, the reading grows with N. Numbers for
# docs/decisions.md § Pipeline and scale-out.
#
#   scripts/bench-merge.sh [SAMPLES] [N...]
set -euo pipefail
cd "$(dirname "$0")/.."
samples="${1:-20000}"
shift || true
counts=("$@")
[ ${#counts[@]} -gt 0 ] || counts=(1 10 100 1000)
cargo build --release --quiet -p ground
ground="${CARGO_TARGET_DIR:-target}/release/ground"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
campaign=(monte-carlo --samples "$samples" --hours 12 --speed-cm-s 15 --impact-angle-deg 60)
echo "| shards | shard runs (s, sequential, 2 threads each) | merge (s) | merged samples.csv (bytes) |"
echo "|---:|---:|---:|---:|"
for n in "${counts[@]}"; do
    start="$(date +%s.%N)"
    for k in $(seq 0 $((n - 1))); do
        "$ground" "${campaign[@]}" --quiet --shard "$k/$n" --out "$work/$n/$k" > /dev/null
    done
    runs="$(echo "$(date +%s.%N) - $start" | bc)"
    start="$(date +%s.%N)"
    "$ground" merge --out "$work/merged-$n" "$work/$n"/* > /dev/null
    merge="$(echo "$(date +%s.%N) - $start" | bc)"
    printf '| %d | %.1f | %.2f | %d |\n' "$n" "$runs" "$merge" "$(stat -c %s "$work/merged-$n/samples.csv")"
done
