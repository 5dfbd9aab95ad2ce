#!/usr/bin/env bash
# Start a single-node Slurm (slurm-wlm 22.05 + munge) on this machine, as root, for
# `cgscale submit` and its tests. See ../shared/notes/liggghts.md, "Slurm on one machine".
#
#   CGSCALE_SLURM_DIR   state, spool, pid and log files (default /tmp/cgscale-slurm)
#   CGSCALE_SLURM_PARTITION   name of the default partition (default debug)
#
# Idempotent: when munged, slurmctld and slurmd already run with the same configuration and
# the node answers, nothing is restarted. A configuration that changed (other directory, other
# CPU count) restarts the daemons this script started, found through their pid files.
# The configuration goes to $CGSCALE_SLURM_DIR/etc/ and is copied to /etc/slurm/ so that
# sbatch, squeue and sinfo find it without SLURM_CONF; a /etc/slurm/slurm.conf that this script
# did not write is never replaced (the script stops with an error instead).
# Stop everything with scripts/slurm-down.sh.
set -euo pipefail

DIR=${CGSCALE_SLURM_DIR:-/tmp/cgscale-slurm}
PARTITION=${CGSCALE_SLURM_PARTITION:-debug}
MARKER="# written by cgscale scripts/slurm-up.sh"
ETC=/etc/slurm
WAIT_S=${CGSCALE_SLURM_WAIT_S:-30}

say() { echo "slurm-up: $*"; }
die() { echo "slurm-up: error: $*" >&2; exit 1; }
tail_of() { [ -f "$1" ] && tail -n "${2:-5}" "$1" | sed 's/^/    /' >&2 || true; }

[ "$(id -u)" -eq 0 ] || die "must run as root (it starts munged, slurmctld and slurmd)"
for exe in munged munge unmunge runuser slurmctld slurmd sinfo scontrol sbatch; do
    command -v "$exe" >/dev/null \
        || die "'$exe' not found; install Slurm with: apt-get install -y slurm-wlm munge (scripts/setup.sh does it)"
done
case "$DIR" in /*) ;; *) die "CGSCALE_SLURM_DIR must be an absolute path, got '$DIR'" ;; esac

NODE=$(hostname -s)
CPUS=$(nproc)
export SLURM_CONF=$ETC/slurm.conf

# ------------------------------------------------------------------ munge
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

munge_ok() { munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }
if munge_ok; then
    say "munged already running"
else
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
    touch /run/munge/.started-by-cgscale
    say "started munged as user munge"
fi

# ------------------------------------------------------------------ configuration
mkdir -p "$DIR/etc" "$DIR/state" "$DIR/spool" "$DIR/run" "$DIR/log"
cat > "$DIR/etc/slurm.conf.new" <<EOF
$MARKER
# single-node Slurm for cgscale; node $NODE (127.0.0.1, so the name need not resolve)
# with $CPUS CPUs; files under $DIR
ClusterName=cgscale
SlurmctldHost=$NODE(127.0.0.1)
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
cat > "$DIR/etc/cgroup.conf.new" <<EOF
$MARKER
CgroupPlugin=cgroup/v1
IgnoreSystemd=yes
EOF

changed=0
for name in slurm.conf cgroup.conf; do
    target=$ETC/$name
    if [ -e "$target" ] && ! grep -qxF "$MARKER" "$target"; then
        rm -f "$DIR/etc/$name.new"
        die "$target exists and was not written by this script; it looks like a real Slurm installation, which this script leaves alone"
    fi
    if ! cmp -s "$DIR/etc/$name.new" "$target" 2>/dev/null; then
        changed=1
    fi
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
    # daemons started with the previous configuration must not keep running with it
    for pair in slurmd:SlurmdPidFile slurmctld:SlurmctldPidFile; do
        if pid=$(daemon_pid "$ETC/slurm.conf" "${pair#*:}"); then stop_daemon "${pair%%:*}" "$pid"; fi
    done
    mkdir -p "$ETC"
    for name in slurm.conf cgroup.conf; do
        cp "$DIR/etc/$name.new" "$ETC/$name"
    done
    say "wrote $ETC/slurm.conf and $ETC/cgroup.conf (node $NODE, CPUs=$CPUS, partition $PARTITION, files under $DIR)"
else
    say "configuration unchanged ($ETC/slurm.conf)"
fi
for name in slurm.conf cgroup.conf; do mv -f "$DIR/etc/$name.new" "$DIR/etc/$name"; done

# ------------------------------------------------------------------ daemons
ctld_up() { scontrol ping 2>/dev/null | grep -q "is UP"; }

if pid=$(daemon_pid "$ETC/slurm.conf" SlurmctldPidFile) && ctld_up; then
    say "slurmctld already running (pid $pid)"
else
    if pid=$(daemon_pid "$ETC/slurm.conf" SlurmctldPidFile); then stop_daemon slurmctld "$pid"; fi
    slurmctld -f "$ETC/slurm.conf" || { tail_of "$DIR/log/slurmctld.log" 10; die "slurmctld did not start (log above: $DIR/log/slurmctld.log)"; }
    for _ in $(seq 1 40); do ctld_up && break; sleep 0.25; done
    ctld_up || { tail_of "$DIR/log/slurmctld.log" 10; die "slurmctld started but 'scontrol ping' does not report it UP (another slurmctld on port 6817?)"; }
    say "started slurmctld (log $DIR/log/slurmctld.log)"
fi

if pid=$(daemon_pid "$ETC/slurm.conf" SlurmdPidFile); then
    say "slurmd already running (pid $pid)"
else
    slurmd -f "$ETC/slurm.conf" -N "$NODE" || { tail_of "$DIR/log/slurmd.log" 10; die "slurmd did not start (log above: $DIR/log/slurmd.log)"; }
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
