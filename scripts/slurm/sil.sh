#!/usr/bin/env bash
# `hil-sim sil` on a Slurm cluster: a job array of shards of the (surface,
# sample) work items and a merge (`ground merge` hands SIL shards to
# `hil-sim merge`; scripts/slurm/submit.sh, same options). Per-sample cost
# for the time limit: 0.02 core-seconds (a full-dynamics truth and two
# decisions; 30,000 samples in 167 s on the reference machine's two
# cores).
#
#   scripts/slurm/sil.sh --out DIR --shards 16 -- --tables T --design D.json --samples 100000
set -euo pipefail
GROUND_CORE_S_PER_ITEM="${GROUND_CORE_S_PER_ITEM:-0.02}" \
    exec "$(dirname "$0")/submit.sh" sil "$@"
