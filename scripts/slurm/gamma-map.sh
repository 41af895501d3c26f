#!/usr/bin/env bash
# `ground gamma-map` on a Slurm cluster: a job array of shards of the cells
# and a merge that also runs the Monte Carlo checks (scripts/slurm/submit.sh;
# same options). Per-cell cost for the time limit: 0.08 core-seconds at the
# default level 3 (137 twelve-hour trajectories at 1,735 per core-second on
# the reference machine, `ground bench`); pass GROUND_CORE_S_PER_ITEM for
# higher levels (level 4: 401 nodes, 0.23).
#
#   scripts/slurm/gamma-map.sh --out DIR --shards 32 -- --speed-step-cm-s 0.25
set -euo pipefail
GROUND_CORE_S_PER_ITEM="${GROUND_CORE_S_PER_ITEM:-0.08}" \
    exec "$(dirname "$0")/submit.sh" gamma-map "$@"
