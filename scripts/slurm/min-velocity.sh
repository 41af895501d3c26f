#!/usr/bin/env bash
# `ground min-velocity` on a Slurm cluster: a job array of shards of the
# maps' rows (each row is searched in order from its first point) and a
# merge (scripts/slurm/submit.sh, same options). Per-row cost for the time
# limit: 6 core-seconds (the default maps: 55 rows, 3,312 points, 1.93 M backward
# trajectories in 146 s on the reference machine's two cores).
#
#   scripts/slurm/min-velocity.sh --out DIR --shards 16 -- --latitude-step-deg 2.5 --longitude-step-deg 2.5
set -euo pipefail
GROUND_CORE_S_PER_ITEM="${GROUND_CORE_S_PER_ITEM:-6}" \
    exec "$(dirname "$0")/submit.sh" min-velocity "$@"
