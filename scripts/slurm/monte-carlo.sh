#!/usr/bin/env bash
# `ground monte-carlo` on a Slurm cluster: a job array of shards and a merge
# (scripts/slurm/submit.sh; same options). Per-sample cost for the time
# limit: 0.01 core-seconds (a 12-hour landing sample takes 1–5 ms on the
# reference machine, `ground bench`; ten times that covers slow grazing
# cases).
#
#   scripts/slurm/monte-carlo.sh --out DIR --shards 16 -- --samples 100000 --rocks nominal
set -euo pipefail
GROUND_CORE_S_PER_ITEM="${GROUND_CORE_S_PER_ITEM:-0.01}" \
    exec "$(dirname "$0")/submit.sh" monte-carlo "$@"
