#!/usr/bin/env bash
# Stop the single-node Slurm that scripts/slurm-up.sh started: slurmd, slurmctld (through the
# pid files its slurm.conf names) and munged if slurm-up.sh started it. Idempotent.
#   --purge   also remove $CGSCALE_SLURM_DIR (default /tmp/cgscale-slurm) and the
#             /etc/slurm/slurm.conf and cgroup.conf that slurm-up.sh wrote
set -euo pipefail

DIR=${CGSCALE_SLURM_DIR:-/tmp/cgscale-slurm}
MARKER="# written by cgscale scripts/slurm-up.sh"
ETC=/etc/slurm
purge=0
case "${1:-}" in
    "") ;;
    --purge) purge=1 ;;
    *) echo "usage: $0 [--purge]" >&2; exit 2 ;;
esac

say() { echo "slurm-down: $*"; }
[ "$(id -u)" -eq 0 ] || { echo "slurm-down: error: must run as root" >&2; exit 1; }

conf=$ETC/slurm.conf
if [ -f "$conf" ] && ! grep -qxF "$MARKER" "$conf"; then
    echo "slurm-down: error: $conf was not written by scripts/slurm-up.sh; not touching that Slurm" >&2
    exit 1
fi

stop_pidfile() {  # stop_pidfile NAME FILE
    local name=$1 file=$2 pid
    if [ -z "$file" ] || [ ! -f "$file" ]; then say "$name not running (no pid file)"; return 0; fi
    pid=$(cat "$file")
    if ! kill -0 "$pid" 2>/dev/null; then say "$name not running"; rm -f "$file"; return 0; fi
    kill "$pid"
    for _ in $(seq 1 40); do kill -0 "$pid" 2>/dev/null || break; sleep 0.25; done
    if kill -0 "$pid" 2>/dev/null; then kill -9 "$pid" 2>/dev/null || true; fi
    say "stopped $name (pid $pid)"
}

key() { [ -f "$conf" ] && sed -n "s/^$1=//p" "$conf" | tail -n 1 || true; }
stop_pidfile slurmd "$(key SlurmdPidFile)"
stop_pidfile slurmctld "$(key SlurmctldPidFile)"

if [ -f /run/munge/.started-by-cgscale ]; then
    stop_pidfile munged /run/munge/munged.pid
    rm -f /run/munge/.started-by-cgscale
else
    say "munged left alone (not started by slurm-up.sh)"
fi

if [ "$purge" -eq 1 ]; then
    rm -rf "$DIR"
    for name in slurm.conf cgroup.conf; do
        if [ -f "$ETC/$name" ] && grep -qxF "$MARKER" "$ETC/$name"; then rm -f "$ETC/$name"; fi
    done
    say "removed $DIR and the configuration in $ETC"
fi
