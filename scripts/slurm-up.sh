#!/usr/bin/env bash
# Start a single-node Slurm (slurm-wlm 22.05 + munge) on this machine, as root, for
# `cgscale submit` and its tests. See ../shared/notes/liggghts.md, "Slurm on one machine".
#
#   scripts/slurm-up.sh [--private]
#
#   CGSCALE_SLURM_DIR          configuration, state, spool, pid and log files (default /tmp/cgscale-slurm)
#   CGSCALE_SLURM_PARTITION    name of the default partition (default debug)
#   CGSCALE_SLURM_SYSTEM_CONF  the system's slurm.conf (default /etc/slurm/slurm.conf)
#   CGSCALE_SLURM_PRIVATE=1    the same as --private
#   CGSCALE_SLURM_CTLD_PORT, CGSCALE_SLURM_SLURMD_PORT   ports (default 6817, 6818; 6827,
#                              6828 with --private, so that another Slurm may keep the defaults)
#
# The configuration is written to $CGSCALE_SLURM_DIR/etc/ (slurm.conf, cgroup.conf). Without
# --private it is copied beside CGSCALE_SLURM_SYSTEM_CONF, so that sbatch, squeue and sinfo find
# it without SLURM_CONF; a system slurm.conf or cgroup.conf that this script did not write is
# never replaced (the script stops before it changes anything). With --private nothing outside
# $CGSCALE_SLURM_DIR is written but munge's files: the daemons run with
# $CGSCALE_SLURM_DIR/etc/slurm.conf, which sbatch, squeue and `cgscale submit` use through
# SLURM_CONF, beside any other Slurm of the machine.
#
# Idempotent: when munged, slurmctld and slurmd already run with the same configuration and
# the node answers, nothing is restarted. A configuration that changed (other mode, directory,
# ports or CPU count) restarts the daemons this script started, found through their pid files.
# Stop everything with scripts/slurm-down.sh (with the same CGSCALE_SLURM_DIR).
set -euo pipefail

private=${CGSCALE_SLURM_PRIVATE:-0}
case "${1:-}" in
    "") ;;
    --private) private=1 ;;
    *) echo "usage: $0 [--private]" >&2; exit 2 ;;
esac
case "$private" in 1|yes|true) private=1 ;; *) private=0 ;; esac

DIR=${CGSCALE_SLURM_DIR:-/tmp/cgscale-slurm}
PARTITION=${CGSCALE_SLURM_PARTITION:-debug}
SYSTEM_CONF=${CGSCALE_SLURM_SYSTEM_CONF:-/etc/slurm/slurm.conf}
MARKER="# written by cgscale scripts/slurm-up.sh"
WAIT_S=${CGSCALE_SLURM_WAIT_S:-30}
if [ "$private" -eq 1 ]; then
    CTLD_PORT=${CGSCALE_SLURM_CTLD_PORT:-6827}
    SLURMD_PORT=${CGSCALE_SLURM_SLURMD_PORT:-6828}
else
    CTLD_PORT=${CGSCALE_SLURM_CTLD_PORT:-6817}
    SLURMD_PORT=${CGSCALE_SLURM_SLURMD_PORT:-6818}
fi

say() { echo "slurm-up: $*"; }
die() { echo "slurm-up: error: $*" >&2; exit 1; }
tail_of() { [ -f "$1" ] && tail -n "${2:-5}" "$1" | sed 's/^/    /' >&2 || true; }
ours() { grep -qxF "$MARKER" "$1" 2>/dev/null; }  # ours FILE: written by this script?

[ "$(id -u)" -eq 0 ] || die "must run as root (it starts munged, slurmctld and slurmd)"
for exe in munged munge unmunge runuser slurmctld slurmd sinfo scontrol sbatch; do
    command -v "$exe" >/dev/null \
        || die "'$exe' not found; install Slurm with: apt-get install -y slurm-wlm munge (scripts/setup.sh does it)"
done
case "$DIR" in /*) ;; *) die "CGSCALE_SLURM_DIR must be an absolute path, got '$DIR'" ;; esac
case "$SYSTEM_CONF" in /*) ;; *) die "CGSCALE_SLURM_SYSTEM_CONF must be an absolute path, got '$SYSTEM_CONF'" ;; esac
for port in "$CTLD_PORT" "$SLURMD_PORT"; do
    case "$port" in ''|*[!0-9]*) die "ports must be numbers, got '$port'" ;; esac
done
[ "$CTLD_PORT" != "$SLURMD_PORT" ] || die "slurmctld and slurmd need two different ports, got $CTLD_PORT twice"

ETC=$(dirname "$SYSTEM_CONF")
OWN=$DIR/etc
NODE=$(hostname -s)
CPUS=$(nproc)
if [ "$private" -eq 1 ]; then CONF=$OWN/slurm.conf; else CONF=$ETC/slurm.conf; fi

# ------------------------------------------------------------------ a Slurm that is not ours
# checked before anything is written: a real Slurm installation is left alone
foreign=""
for target in "$ETC/slurm.conf" "$ETC/cgroup.conf"; do
    if [ -e "$target" ] && ! ours "$target"; then foreign=${foreign:-$target}; fi
done
if [ -n "$foreign" ] && [ "$private" -eq 0 ]; then
    die "$foreign exists and was not written by this script (a real Slurm, left alone); run 'scripts/slurm-up.sh --private' for a Slurm of its own beside it, used with SLURM_CONF=$OWN/slurm.conf"
fi
[ -z "$foreign" ] || say "$foreign is another Slurm's; leaving it alone (--private)"
export SLURM_CONF=$CONF

# ------------------------------------------------------------------ munge
munge_ok() { munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }
if munge_ok; then
    say "munged already running"
else
    mkdir -p /run/munge /var/log/munge /var/lib/munge /etc/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge /etc/munge
    chmod 0755 /run/munge
    chmod 0700 /etc/munge /var/log/munge
    if [ ! -s /etc/munge/munge.key ]; then
        if command -v mungekey >/dev/null; then
            mungekey --create --keyfile=/etc/munge/munge.key
        else
            dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
        fi
        say "created /etc/munge/munge.key"
    fi
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
    if [ -f /run/munge/munged.pid ]; then
        pid=$(cat /run/munge/munged.pid)
        if kill -0 "$pid" 2>/dev/null; then
            say "munged (pid $pid) does not answer; stopping it"
            kill "$pid"
            sleep 1
        fi
        rm -f /run/munge/munged.pid
    fi
    # a socket left by a killed munged makes the new one refuse to start
    rm -f /run/munge/munge.socket.2 /run/munge/munge.socket.2.lock
    runuser -u munge -- munged || { tail_of /var/log/munge/munged.log; die "munged did not start (log above)"; }
    for _ in $(seq 1 20); do munge_ok && break; sleep 0.25; done
    munge_ok || { tail_of /var/log/munge/munged.log; die "munged started but 'munge -n | unmunge' fails"; }
    echo "$DIR" > /run/munge/.started-by-cgscale  # slurm-down.sh of this directory stops it
    say "started munged as user munge"
fi

# ------------------------------------------------------------------ configuration
mkdir -p "$OWN" "$DIR/state" "$DIR/spool" "$DIR/run" "$DIR/log"
cat > "$OWN/slurm.conf.new" <<EOF
$MARKER
# single-node Slurm for cgscale; node $NODE (127.0.0.1, so the name need not resolve)
# with $CPUS CPUs; files under $DIR
ClusterName=cgscale
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
SchedulerParameters=sched_interval=2
MaxArraySize=1001
KillWait=5
InactiveLimit=0
MinJobAge=300
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$CPUS State=UNKNOWN
PartitionName=$PARTITION Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
cat > "$OWN/cgroup.conf.new" <<EOF
$MARKER
CgroupPlugin=cgroup/v1
IgnoreSystemd=yes
EOF

changed=0
for name in slurm.conf cgroup.conf; do
    cmp -s "$OWN/$name.new" "$OWN/$name" 2>/dev/null || changed=1
    if [ "$private" -eq 0 ]; then cmp -s "$OWN/$name.new" "$ETC/$name" 2>/dev/null || changed=1; fi
done

daemon_pid() {  # pid of a daemon from the pid file named in a slurm.conf, if it is alive
    local conf=$1 key=$2 file pid
    [ -f "$conf" ] || return 1
    file=$(sed -n "s/^$key=//p" "$conf" | tail -n 1)
    [ -n "$file" ] && [ -f "$file" ] || return 1
    pid=$(cat "$file")
    kill -0 "$pid" 2>/dev/null || return 1
    echo "$pid"
}

stop_daemon() {  # stop_daemon NAME PID: SIGTERM, wait up to 10 s, then SIGKILL
    local name=$1 pid=$2
    say "stopping $name (pid $pid)"
    kill "$pid" 2>/dev/null || return 0
    for _ in $(seq 1 40); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.25; done
    kill -9 "$pid" 2>/dev/null || true
}

if [ "$changed" -eq 1 ]; then
    # daemons started with the previous configuration must not keep running with it: those of
    # this directory, and without --private those of the system configuration if it is ours
    old_confs=("$OWN/slurm.conf")
    if [ "$private" -eq 0 ] && ours "$ETC/slurm.conf"; then old_confs+=("$ETC/slurm.conf"); fi
    for old in "${old_confs[@]}"; do
        for pair in slurmd:SlurmdPidFile slurmctld:SlurmctldPidFile; do
            if pid=$(daemon_pid "$old" "${pair#*:}"); then stop_daemon "${pair%%:*}" "$pid"; fi
        done
    done
    for name in slurm.conf cgroup.conf; do mv -f "$OWN/$name.new" "$OWN/$name"; done
    if [ "$private" -eq 1 ]; then
        say "wrote $OWN/slurm.conf and cgroup.conf (node $NODE, CPUs=$CPUS, partition $PARTITION, ports $CTLD_PORT/$SLURMD_PORT); nothing written to $ETC"
    else
        mkdir -p "$ETC"
        for name in slurm.conf cgroup.conf; do cp "$OWN/$name" "$ETC/$name"; done
        say "wrote $ETC/slurm.conf and $ETC/cgroup.conf (node $NODE, CPUs=$CPUS, partition $PARTITION, files under $DIR)"
    fi
else
    rm -f "$OWN/slurm.conf.new" "$OWN/cgroup.conf.new"
    say "configuration unchanged ($CONF)"
fi

# ------------------------------------------------------------------ daemons
ctld_up() { scontrol ping 2>/dev/null | grep -q "is UP"; }

if pid=$(daemon_pid "$CONF" SlurmctldPidFile) && ctld_up; then
    say "slurmctld already running (pid $pid)"
else
    if pid=$(daemon_pid "$CONF" SlurmctldPidFile); then stop_daemon slurmctld "$pid"; fi
    slurmctld -f "$CONF" || { tail_of "$DIR/log/slurmctld.log" 10; die "slurmctld did not start (log above: $DIR/log/slurmctld.log)"; }
    for _ in $(seq 1 40); do ctld_up && break; sleep 0.25; done
    ctld_up || { tail_of "$DIR/log/slurmctld.log" 10; die "slurmctld started but 'scontrol ping' does not report it UP (another slurmctld on port $CTLD_PORT?)"; }
    say "started slurmctld (log $DIR/log/slurmctld.log)"
fi

if pid=$(daemon_pid "$CONF" SlurmdPidFile); then
    say "slurmd already running (pid $pid)"
else
    slurmd -f "$CONF" -N "$NODE" || { tail_of "$DIR/log/slurmd.log" 10; die "slurmd did not start (log above: $DIR/log/slurmd.log)"; }
    say "started slurmd (log $DIR/log/slurmd.log)"
fi

# ------------------------------------------------------------------ wait for the node
state=""
deadline=$((SECONDS + WAIT_S))
while [ "$SECONDS" -lt "$deadline" ]; do
    state=$(sinfo -h -n "$NODE" -o %T 2>/dev/null | head -n 1 || true)
    case "$state" in
        idle|mixed|allocated|completing) break ;;
        down*|drain*|drained*)
            scontrol update NodeName="$NODE" State=RESUME 2>/dev/null || true ;;
    esac
    sleep 0.5
done
case "$state" in
    idle|mixed|allocated|completing) ;;
    *)
        tail_of "$DIR/log/slurmd.log" 10
        die "node $NODE is '${state:-not listed}' after ${WAIT_S} s, not idle (slurmd log above; scontrol show node $NODE says why)" ;;
esac
say "node $NODE is $state in partition $PARTITION ($CPUS CPUs); sbatch is ready"
if [ "$private" -eq 1 ]; then say "use it with: export SLURM_CONF=$CONF"; fi
