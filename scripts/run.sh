#!/usr/bin/env bash
# The main job on the embedded default scenario (didymos-post-impact):
# cross-build the flight core for the on-board target and report its size,
# then run the whole ground chain with reduced grids and samples
# (`ground pipeline --quick`): γ̃ maps and settle boundaries, minimum
# speeds, point and robust design, Monte Carlo validation, flight tables,
# the SIL campaign and the report, in out/quick/<stage>/ (report:
# out/quick/report/report.html). A second run recomputes only what
# changed. Extra arguments go to `ground pipeline` (see its --help).
set -euo pipefail
cd "$(dirname "$0")/.."

./scripts/flight-size.sh

echo
echo "== ground pipeline --quick (default scenario; files in out/quick)"
cargo build --release --quiet -p ground -p hil-sim
"${CARGO_TARGET_DIR:-target}/release/ground" pipeline --quick --run quick "$@"
