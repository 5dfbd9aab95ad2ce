#!/usr/bin/env bash
# Stop the single-node Slurm that scripts/slurm-up.sh started (with or without --private) from
# CGSCALE_SLURM_DIR (default /tmp/cgscale-slurm): slurmd, slurmctld (through the pid files
# its slurm.conf names) and munged if slurm-up.sh started it for this directory. Idempotent.
#   --purge   also remove $CGSCALE_SLURM_DIR and the slurm.conf and cgroup.conf that
#             slurm-up.sh wrote for it beside CGSCALE_SLURM_SYSTEM_CONF (default
#             /etc/slurm/slurm.conf); files it did not write are never removed
set -euo pipefail

DIR=${CGSCALE_SLURM_DIR:-/tmp/cgscale-slurm}
SYSTEM_CONF=${CGSCALE_SLURM_SYSTEM_CONF:-/etc/slurm/slurm.conf}
MARKER="# written by cgscale scripts/slurm-up.sh"
ETC=$(dirname "$SYSTEM_CONF")
purge=0
case "${1:-}" in
    "") ;;
    --purge) purge=1 ;;
    *) echo "usage: $0 [--purge]" >&2; exit 2 ;;
esac

say() { echo "slurm-down: $*"; }
ours() { grep -qxF "$MARKER" "$1" 2>/dev/null; }
mine() { ours "$1" && grep -qxF "StateSaveLocation=$DIR/state" "$1"; }  # written for $DIR?
[ "$(id -u)" -eq 0 ] || { echo "slurm-down: error: must run as root" >&2; exit 1; }

# the configuration the daemons of $DIR were started with: its own copy, or (written by an
# older slurm-up.sh) the system one if that was written for $DIR
conf=$DIR/etc/slurm.conf
if [ ! -f "$conf" ] && mine "$ETC/slurm.conf"; then conf=$ETC/slurm.conf; fi
if [ -f "$conf" ] && ! ours "$conf"; then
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

# munged is stopped by the directory whose slurm-up.sh started it (an empty mark: an older one)
started=/run/munge/.started-by-cgscale
if [ -f "$started" ] && { [ ! -s "$started" ] || [ "$(cat "$started")" = "$DIR" ]; }; then
    stop_pidfile munged /run/munge/munged.pid
    rm -f "$started"
else
    say "munged left alone (not started by slurm-up.sh for $DIR)"
fi

if [ "$purge" -eq 1 ]; then
    rm -rf "$DIR"
    removed=""
    if mine "$ETC/slurm.conf"; then
        for name in slurm.conf cgroup.conf; do
            if ours "$ETC/$name"; then rm -f "$ETC/$name"; fi
        done
        removed=" and the configuration in $ETC"
    fi
    say "removed $DIR$removed"
fi
