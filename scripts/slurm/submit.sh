#!/usr/bin/env bash
# Submit a sharded `ground` campaign to Slurm: a job array of N shards
# (`--shard K/N`, one array task each) and a merge job that runs when every
# task has succeeded (`--dependency=afterok`).
#
#   scripts/slurm/submit.sh COMMAND --out DIR [--shards N] [--cpus C]
#                           [--mem-per-cpu MB] [--time MIN] [--partition P]
#                           [--account A] -- ARGUMENTS...
#   scripts/slurm/submit.sh --resubmit DIR INDICES
#
# COMMAND is a campaign with --shard (`ground monte-carlo`, `ground
# gamma-map`, `ground min-velocity`, `ground design validate` as
# design-validate, `hil-sim sil`);
# ARGUMENTS are that command's own options (the campaign), as for a single
# run. The shards write DIR/shards/K, the merge DIR/merged (byte for byte
# the files of a single run), Slurm's logs DIR/logs. The job scripts are
# kept in DIR/slurm so that a failed task can be resubmitted alone:
# `--resubmit DIR 3,5` submits array indices 3 and 5 again (each resumes
# its shard's finished items) and a new merge that waits for them. The
# job ids are printed, and written to DIR/slurm/jobs.
#
# The time limit comes from the work size unless --time is given: the
# command's work items (`ground COMMAND ARGUMENTS --work-items`) times a
# per-item cost measured on the reference machine (the wrappers
# monte-carlo.sh and gamma-map.sh pass it as GROUND_CORE_S_PER_ITEM), per
# shard, divided by the CPUs of a task, three times over plus 5 minutes.
#
# The `ground` binary: $GROUND if set, else target/release/ground built
# here first (a cluster shares the file system between login and compute
# nodes).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"

die() {
    echo "submit.sh: $*" >&2
    exit 2
}

submit_merge() {
    # submit_merge DIR DEPENDENCY_JOB
    local dir="$1" dependency="$2"
    sbatch --parsable --dependency="afterok:$dependency" --kill-on-invalid-dep=no \
        "$dir/slurm/merge.sbatch"
}

if [ "${1:-}" = "--resubmit" ]; then
    [ $# -eq 3 ] || die "usage: $0 --resubmit DIR INDICES (e.g. 3 or 1,4-6)"
    dir="$(cd "$2" && pwd)"
    [ -f "$dir/slurm/shard.sbatch" ] || die "$dir/slurm/shard.sbatch: not a submitted run"
    array="$(sbatch --parsable --array="$3" "$dir/slurm/shard.sbatch")"
    merge="$(submit_merge "$dir" "$array")"
    echo "resubmitted array indices $3 as job $array; merge job $merge"
    echo "array=$array merge=$merge" >> "$dir/slurm/jobs"
    exit 0
fi

[ $# -ge 1 ] || die "usage: $0 COMMAND --out DIR [--shards N] ... -- ARGUMENTS"
command="$1"
shift
case "$command" in
    monte-carlo | gamma-map | min-velocity | sil | design-validate) ;;
    *) die "COMMAND $command: expected monte-carlo, gamma-map, min-velocity, design-validate or sil (the commands with --shard)" ;;
esac
out="" shards=8 cpus=2 mem_per_cpu=1024 time_min="" partition="" account=""
while [ $# -gt 0 ]; do
    case "$1" in
        --out) out="$2"; shift 2 ;;
        --shards) shards="$2"; shift 2 ;;
        --cpus) cpus="$2"; shift 2 ;;
        --mem-per-cpu) mem_per_cpu="$2"; shift 2 ;;
        --time) time_min="$2"; shift 2 ;;
        --partition) partition="$2"; shift 2 ;;
        --account) account="$2"; shift 2 ;;
        --) shift; break ;;
        *) die "$1: unknown option (the campaign's own options go after --)" ;;
    esac
done
[ -n "$out" ] || die "--out DIR is required"
[[ "$shards" =~ ^[1-9][0-9]*$ ]] || die "--shards $shards: expected a positive whole number"
[[ "$cpus" =~ ^[1-9][0-9]*$ ]] || die "--cpus $cpus: expected a positive whole number"
[[ "$mem_per_cpu" =~ ^[1-9][0-9]*$ ]] || die "--mem-per-cpu $mem_per_cpu: expected megabytes, a positive whole number"
[ -z "$time_min" ] || [[ "$time_min" =~ ^[1-9][0-9]*$ ]] || die "--time $time_min: expected minutes, a positive whole number"
campaign=("$@")

if [ -z "${GROUND:-}" ]; then
    (cd "$root" && cargo build --release --quiet -p ground -p hil-sim)
    GROUND="${CARGO_TARGET_DIR:-$root/target}/release/ground"
fi
[ -x "$GROUND" ] || die "GROUND=$GROUND: not an executable"
# The SIL is hil-sim's (beside ground); `ground merge` hands its shards there.
program=("$GROUND" "$command")
# A task run again resumes its shard where the command can; a validation
# or minimum-speed shard (no incremental file) is computed again.
resume=" --resume"
case "$command" in
    sil)
        program=("$(dirname "$GROUND")/hil-sim" sil)
        [ -x "${program[0]}" ] || die "${program[0]}: not built (cargo build --release -p hil-sim)"
        ;;
    design-validate)
        program=("$GROUND" design validate)
        resume=""
        ;;
    min-velocity) resume="" ;;
esac

# The work size, and from it the time limit.
items_line="$("${program[@]}" "${campaign[@]}" --work-items)" ||
    die "the campaign's options are refused by ${program[*]} (above)"
items="${items_line%% *}"
work="$items_line"
if [ -z "$time_min" ]; then
    cost="${GROUND_CORE_S_PER_ITEM:-1}"
    time_min="$(awk -v n="$items" -v k="$shards" -v c="$cost" -v p="$cpus" \
        'BEGIN { per = n / k; if (per < 1) per = 1; printf "%d", 3 * per * c / p / 60 + 5 }')"
fi

mkdir -p "$out"
dir="$(cd "$out" && pwd)"
mkdir -p "$dir/slurm" "$dir/logs" "$dir/shards"
options=(--cpus-per-task="$cpus" --mem-per-cpu="$mem_per_cpu" --time="$time_min")
[ -z "$partition" ] || options+=(--partition="$partition")
[ -z "$account" ] || options+=(--account="$account")
quoted="$(printf ' %q' "${campaign[@]}")"
merge_dirs="$(for k in $(seq 0 $((shards - 1))); do printf ' %q' "$dir/shards/$k"; done)"

cat > "$dir/slurm/shard.sbatch" << EOF
#!/usr/bin/env bash
#SBATCH --job-name=ground-$command-shard
#SBATCH --array=0-$((shards - 1))
#SBATCH --output=$dir/logs/shard-%a.out
$(printf '#SBATCH %s\n' "${options[@]}")
# Shard \$SLURM_ARRAY_TASK_ID of $shards of \`ground $command\` ($work); a
# task run again resumes its shard's finished items.
set -euo pipefail
exec $(printf ' %q' "${program[@]}")$quoted \\
    --shard "\$SLURM_ARRAY_TASK_ID/$shards" --out "$dir/shards/\$SLURM_ARRAY_TASK_ID" \\
    --threads "\$SLURM_CPUS_PER_TASK"$resume --quiet
EOF

cat > "$dir/slurm/merge.sbatch" << EOF
#!/usr/bin/env bash
#SBATCH --job-name=ground-$command-merge
#SBATCH --output=$dir/logs/merge.out
#SBATCH --cpus-per-task=$cpus
#SBATCH --mem-per-cpu=$mem_per_cpu
#SBATCH --time=$time_min
$( [ -z "$partition" ] || echo "#SBATCH --partition=$partition")
$( [ -z "$account" ] || echo "#SBATCH --account=$account")
# The merge of the $shards shards into $dir/merged.
set -euo pipefail
exec $(printf '%q' "$GROUND") merge --out "$dir/merged" --threads "\$SLURM_CPUS_PER_TASK"$merge_dirs
EOF

array="$(sbatch --parsable "$dir/slurm/shard.sbatch")"
merge="$(submit_merge "$dir" "$array")"
echo "ground $command: $work in $shards shards, array job $array (--cpus-per-task=$cpus --mem-per-cpu=${mem_per_cpu}M --time=$time_min), merge job $merge -> $dir/merged"
echo "array=$array merge=$merge" > "$dir/slurm/jobs"
