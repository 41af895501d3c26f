#!/usr/bin/env bash
# Scale-out check on a real single-node Slurm cluster (scripts/slurm/
# cluster.sh: munged, slurmctld and slurmd on localhost, installed from
# Debian when missing):
#
# 1. a sharded Monte Carlo campaign (4 shards) and a sharded γ̃ map (3
#    shards) submitted as job arrays with a dependent merge job
#    (scripts/slurm/monte-carlo.sh, gamma-map.sh); their merged files must
#    equal a single-node run's byte for byte (all but run.json);
# 3. `ground pipeline --slurm --slurm-shards 2` on the smoke profile:
#    every stage a job depending on the jobs of the stages it reads, the
#    campaign stages job arrays of shards with a merge; a second submission
#    finds every stage up to date and submits nothing, and the same
#    pipeline computed here in one piece gives the same files.
# 2. a killed shard: one array task of a larger campaign is killed while it
#    runs; the merge job never starts (afterok), `ground merge` refuses
#    naming the shard, and resubmitting only that array index
#    (submit.sh --resubmit) resumes it and completes the merge, again equal
#    to the single-node run.
#
# It stops the daemons it started. Work files in $SLURM_CHECK_DIR (default:
# a new temporary directory).
set -euo pipefail
cd "$(dirname "$0")/.."
export SOURCE_DATE_EPOCH=1790000000
work="${SLURM_CHECK_DIR:-$(mktemp -d)}"
mkdir -p "$work"
work="$(cd "$work" && pwd)"
state="${GROUND_SLURM_STATE:-${TMPDIR:-/tmp}/ground-slurm}"

started=0
if ! { [ -f "$state/slurmctld.pid" ] && kill -0 "$(cat "$state/slurmctld.pid")" 2> /dev/null; }; then
    started=1
fi
scripts/slurm/cluster.sh start
if [ "$started" = 1 ]; then
    trap 'scripts/slurm/cluster.sh stop' EXIT
fi
eval "$(scripts/slurm/cluster.sh env)"

cargo build --release --quiet -p ground -p hil-sim
export GROUND="$PWD/target/release/ground"

fail() {
    echo "slurm-check: FAILED: $*" >&2
    exit 1
}

# state_of JOB: the job's state (of its first task for an array).
state_of() { scontrol show job "$1" 2> /dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1; }

# wait_done JOB SECONDS: until the job has COMPLETED (fails on any other end).
wait_done() {
    local job="$1" seconds="$2" state
    for _ in $(seq "$seconds"); do
        state="$(state_of "$job")"
        case "$state" in
            COMPLETED) return 0 ;;
            FAILED | CANCELLED | TIMEOUT | OUT_OF_MEMORY | NODE_FAIL)
                fail "job $job ended $state" ;;
        esac
        sleep 1
    done
    fail "job $job not done after ${seconds} s (state $(state_of "$job"))"
}

# same_files SINGLE MERGED: every file but run.json, byte for byte.
same_files() {
    local single="$1" merged="$2" count=0 name
    for path in "$single"/*; do
        name="$(basename "$path")"
        [ "$name" = run.json ] && continue
        cmp -s "$path" "$merged/$name" || fail "$merged/$name differs from the single-node run's"
        count=$((count + 1))
    done
    for path in "$merged"/*; do
        [ -e "$single/$(basename "$path")" ] || fail "$path: not written by the single-node run"
    done
    echo "  $count files identical to the single-node run's ($merged)"
}

jobs_of() { sed -n "s/.*$2=\([0-9]*\).*/\1/p" "$1/slurm/jobs" | tail -n 1; }

campaign=(--samples 600 --hours 12 --rocks nominal --speed-sigma-cm-s 0.5 --impact-angle-sigma-deg 5)
map=(--speed-min-cm-s 2 --speed-max-cm-s 14 --speed-step-cm-s 4 --angle-max-deg 60
    --angle-step-deg 20 --level 1 --surfaces smooth,nominal-rocks
    --check-cells 2:0,10:60 --check-samples 20)

echo "== single-node reference runs"
"$GROUND" monte-carlo "${campaign[@]}" --quiet --out "$work/single-monte-carlo" | tail -n 1
"$GROUND" gamma-map "${map[@]}" --quiet --out "$work/single-gamma-map" | tail -n 1

echo "== job arrays with a dependent merge"
scripts/slurm/monte-carlo.sh --out "$work/slurm-monte-carlo" --shards 4 --cpus 1 -- "${campaign[@]}"
scripts/slurm/gamma-map.sh --out "$work/slurm-gamma-map" --shards 3 --cpus 1 -- "${map[@]}"
wait_done "$(jobs_of "$work/slurm-monte-carlo" merge)" 300
wait_done "$(jobs_of "$work/slurm-gamma-map" merge)" 300
same_files "$work/single-monte-carlo" "$work/slurm-monte-carlo/merged"
same_files "$work/single-gamma-map" "$work/slurm-gamma-map/merged"

echo "== a killed shard, detected by the merge and resubmitted alone"
long=(--samples 30000 --hours 12 --speed-cm-s 15 --impact-angle-deg 60)
run="$work/slurm-killed"
scripts/slurm/monte-carlo.sh --out "$run" --shards 3 --cpus 2 -- "${long[@]}"
array="$(jobs_of "$run" array)"
merge="$(jobs_of "$run" merge)"
# Wait until task 1 runs and has written some rows, then kill it.
for _ in $(seq 600); do
    rows=0
    # A running shard writes into its staging directory (shards/1.partial).
    [ -f "$run/shards/1.partial/samples.csv" ] && rows="$(wc -l < "$run/shards/1.partial/samples.csv")"
    [ "$(state_of "${array}_1")" = RUNNING ] && [ "$rows" -gt 50 ] && break
    sleep 0.1
done
[ "$(state_of "${array}_1")" = RUNNING ] || fail "array task ${array}_1 never seen running"
scancel --signal=KILL "${array}_1"
for _ in $(seq 120); do
    case "$(state_of "${array}_1")" in RUNNING | COMPLETING | "") sleep 1 ;; *) break ;; esac
done
echo "  task ${array}_1 killed: $(state_of "${array}_1")"
wait_done "${array}_0" 300
wait_done "${array}_2" 300
sleep 2
[ "$(state_of "$merge")" = PENDING ] || fail "merge job $merge is $(state_of "$merge"), expected PENDING (its dependency failed)"
scontrol show job "$merge" | grep -q "Reason=DependencyNeverSatisfied" ||
    fail "merge job $merge: expected Reason=DependencyNeverSatisfied"
if "$GROUND" merge --out "$run/merged" "$run"/shards/{0,1,2} 2> "$work/merge.err"; then
    fail "ground merge accepted the killed shard"
fi
grep -q "1/3 in $run/shards/1" "$work/merge.err" || fail "the merge did not name shard 1/3: $(cat "$work/merge.err")"
echo "  ground merge: $(cat "$work/merge.err")"
scancel "$merge"
scripts/slurm/submit.sh --resubmit "$run" 1
wait_done "$(jobs_of "$run" merge)" 600
grep -q "resumed from samples.csv" "$run/logs/shard-1.out" || fail "the resubmitted task did not resume"
resumed="$(sed -n 's/.*(\([0-9]*\) resumed from samples.csv.*/\1/p' "$run/logs/shard-1.out" | tail -n 1)"
[ "${resumed:-0}" -gt 0 ] || fail "the resubmitted task resumed no samples"
echo "  resubmitted task resumed $resumed samples"
"$GROUND" monte-carlo "${long[@]}" --quiet --out "$work/single-killed" | tail -n 1
same_files "$work/single-killed" "$run/merged"
echo "== ground pipeline --slurm (smoke profile): the stages as dependent jobs, the campaign stages as job arrays of 2 shards with a merge"
"$GROUND" pipeline --profile smoke --slurm --slurm-shards 2 --run slurm --out "$work/pipeline" | tee "$work/pipeline-submit.txt"
report_job="$(sed -n 's/^report *submitted as job \([0-9]*\).*/\1/p' "$work/pipeline-submit.txt")"
[ -n "$report_job" ] || fail "no report job submitted"
wait_done "$report_job" 600
[ -s "$work/pipeline/slurm/report/report.html" ] || fail "the pipeline's report is missing"
"$GROUND" pipeline --profile smoke --slurm --run slurm --out "$work/pipeline" | tee "$work/pipeline-again.txt"
[ "$(grep -c 'up to date' "$work/pipeline-again.txt")" = 8 ] || fail "a second --slurm submission should find all 8 stages up to date"
# The same stages computed here, in one piece: the same files (the
# report aside, which shows the stages' wall times).
digests() {
    for stage in maps min-speed design-point design-robust validation tables sil; do
        echo "$stage $(sed -n 's/.*"outputs_digest": "\([0-9a-f]*\)".*/\1/p' "$work/pipeline/slurm/pipeline/$stage.json")"
    done
}
digests > "$work/digests-slurm.txt"
"$GROUND" pipeline --profile smoke --run slurm --out "$work/pipeline" --threads 2 --force > /dev/null
digests > "$work/digests-local.txt"
diff "$work/digests-slurm.txt" "$work/digests-local.txt" ||
    fail "the sharded Slurm pipeline's stage files differ from a single-node run's"
echo "  every stage's files identical to a single-node pipeline's"
echo "slurm-check: passed"
