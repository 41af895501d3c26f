#!/usr/bin/env bash
# `ground design validate` on a Slurm cluster: a job array of shards of the
# (design, surface model, sample) work items and a merge
# (scripts/slurm/submit.sh, same options). Per-sample cost for the time
# limit: 0.005 core-seconds (2 designs × 3 surfaces × 10,000 samples in
# 36–51 s on the reference machine's two cores).
#
#   scripts/slurm/design-validate.sh --out DIR --shards 8 -- --designs point.json,robust.json --samples 100000
set -euo pipefail
GROUND_CORE_S_PER_ITEM="${GROUND_CORE_S_PER_ITEM:-0.005}" \
    exec "$(dirname "$0")/submit.sh" design-validate "$@"
