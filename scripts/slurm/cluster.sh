#!/usr/bin/env bash
# A single-node Slurm cluster on this machine (munged, slurmctld, slurmd on
# localhost), for the scale-out tests and for trying the submission scripts
# without a cluster.
#
#   scripts/slurm/cluster.sh start    install slurm-wlm and munge from Debian
#                                     if missing, write the configuration and
#                                     start the three daemons
#   scripts/slurm/cluster.sh env      print `export SLURM_CONF=...` for the
#                                     clients (eval "$(... env)")
#   scripts/slurm/cluster.sh stop     stop the daemons this script started
#
# Everything lives under $GROUND_SLURM_STATE (default
# ${TMPDIR:-/tmp}/ground-slurm): key, sockets, spool, logs. The daemons run
# as the calling user (root in CI); nothing is written outside that
# directory, and `stop` stops only the processes whose pid files are there.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
state="${GROUND_SLURM_STATE:-${TMPDIR:-/tmp}/ground-slurm}"
conf="$state/slurm.conf"

install_packages() {
    if command -v slurmctld > /dev/null && command -v munged > /dev/null; then
        return
    fi
    if [ "$(id -u)" = 0 ]; then apt=(apt-get); else apt=(sudo apt-get); fi
    "${apt[@]}" update -q
    DEBIAN_FRONTEND=noninteractive "${apt[@]}" install -y -q slurm-wlm munge
}

running() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2> /dev/null; }

wait_for() {
    local what="$1" seconds="$2"
    shift 2
    for _ in $(seq "$((seconds * 5))"); do
        if "$@" > /dev/null 2>&1; then return 0; fi
        sleep 0.2
    done
    echo "cluster.sh: $what did not come up in ${seconds} s; its log:" >&2
    return 1
}

start() {
    install_packages
    mkdir -p "$state"/{munge,ctld,slurmd}
    chmod 700 "$state/munge"
    if [ ! -f "$state/munge/munge.key" ]; then
        dd if=/dev/urandom of="$state/munge/munge.key" bs=1024 count=1 status=none
        chmod 400 "$state/munge/munge.key"
    fi
    if ! running "$state/munge/munged.pid"; then
        munged --force \
            --key-file="$state/munge/munge.key" \
            --socket="$state/munge/munge.socket" \
            --pid-file="$state/munge/munged.pid" \
            --log-file="$state/munge/munged.log" \
            --seed-file="$state/munge/munged.seed"
    fi
    wait_for munged 10 munge --socket="$state/munge/munge.socket" -n ||
        { cat "$state/munge/munged.log" >&2; exit 1; }
    local host cpus memory_mb
    host="$(hostname -s)"
    cpus="$(nproc)"
    # Leave a quarter of the memory to the machine.
    memory_mb="$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 3 / 4 }' /proc/meminfo)"
    sed -e "s|@HOST@|$host|g" -e "s|@CPUS@|$cpus|g" -e "s|@MEMORY_MB@|$memory_mb|g" \
        -e "s|@STATE@|$state|g" -e "s|@USER@|$(id -un)|g" \
        -e "s|@CTLD_PORT@|${GROUND_SLURMCTLD_PORT:-16817}|g" \
        -e "s|@SLURMD_PORT@|${GROUND_SLURMD_PORT:-16818}|g" \
        "$here/slurm.conf.in" > "$conf"
    export SLURM_CONF="$conf"
    if ! running "$state/slurmctld.pid"; then
        slurmctld -f "$conf" -i
    fi
    wait_for slurmctld 30 scontrol ping ||
        { tail -n 30 "$state/slurmctld.log" >&2; exit 1; }
    if ! running "$state/slurmd.pid"; then
        slurmd -f "$conf"
    fi
    wait_for "slurmd (node idle)" 60 \
        bash -c "sinfo -h -N -o '%T' | grep -qE '^(idle|mixed|allocated)'" ||
        { tail -n 30 "$state/slurmd.log" >&2; sinfo -N >&2 || true; exit 1; }
    echo "single-node Slurm up: node $host, $cpus CPUs, $memory_mb MB; clients need SLURM_CONF=$conf"
}

stop() {
    local pid_file
    for pid_file in "$state/slurmd.pid" "$state/slurmctld.pid" "$state/munge/munged.pid"; do
        if running "$pid_file"; then
            local pid
            pid="$(cat "$pid_file")"
            kill "$pid"
            for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.2; done
            kill -9 "$pid" 2> /dev/null || true
        fi
        rm -f "$pid_file"
    done
    echo "single-node Slurm stopped"
}

case "${1:-}" in
    start) start ;;
    stop) stop ;;
    env) echo "export SLURM_CONF=$conf" ;;
    *)
        echo "usage: $0 start|env|stop" >&2
        exit 2
        ;;
esac
