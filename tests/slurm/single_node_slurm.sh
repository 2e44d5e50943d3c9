#!/usr/bin/env bash
# Starts a single-node Slurm (one node of 2 CPUs; munged, slurmctld and slurmd as root) in a
# directory of its own, runs a command against it, and stops every daemon it started when the
# command ends, whatever the outcome:
#   single_node_slurm.sh WORK_DIR COMMAND...
# SLURM_CONF points the command's sbatch/squeue at this cluster; SLURM_LOG is slurmctld's log. Exits 77 (ctest: skipped) when
# Slurm or munge is not installed or the script does not run as root.
set -euo pipefail
work="$1"
shift
for tool in munged slurmctld slurmd sbatch; do
  if ! command -v "$tool" >/dev/null && [[ ! -x /usr/sbin/$tool ]]; then
    echo "SKIPPED: $tool is not installed (apt-get install slurm-wlm munge; .ci/build.sh test does)"
    exit 77
  fi
done
if [[ $(id -u) != 0 ]]; then
  echo "SKIPPED: a single-node Slurm needs root to start munged, slurmctld and slurmd"
  exit 77
fi
export PATH="$PATH:/usr/sbin"

rm -rf "$work"
mkdir -p "$work"/{state,spool,log}
work=$(cd "$work" && pwd)
pids=()
stop() {
  local pid i
  [[ -n "${SLURM_CONF:-}" ]] && squeue -h -o %i 2>/dev/null | xargs -r scancel 2>/dev/null || true
  # slurmd, slurmctld, then munged: the reverse of the order they started in.
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    pid=${pids[i]}
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
}
trap stop EXIT
trap 'exit 143' INT TERM HUP

# munge: a key of our own, the daemon on a socket of our own.
dd if=/dev/urandom of="$work/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge.key"
munged --force --key-file="$work/munge.key" --socket="$work/munge.socket" \
  --pid-file="$work/munged.pid" --log-file="$work/log/munged.log" --seed-file="$work/munge.seed" \
  --foreground >"$work/log/munged.out" 2>&1 &
pids+=($!)

host=$(hostname -s)
mem_mb=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 256 ))
port=$(( 20000 + RANDOM % 20000 ))
export SLURM_CONF="$work/slurm.conf" SLURM_LOG="$work/log/slurmctld.log"
cat >"$SLURM_CONF" <<CONF
ClusterName=refine-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge.socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool/%n
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
MailProg=/bin/true
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 RealMemory=$mem_mb State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

for _ in $(seq 50); do [[ -S "$work/munge.socket" ]] && break; sleep 0.1; done
mkdir -p "$work/spool/$host"
slurmctld -D -i -f "$SLURM_CONF" >"$work/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$work/log/slurmd.out" 2>&1 &
pids+=($!)

# The node is up when sinfo calls it idle.
for _ in $(seq 100); do
  sinfo -h -o %t 2>/dev/null | grep -qx idle && break
  sleep 0.2
done
if ! sinfo -h -o %t 2>/dev/null | grep -qx idle; then
  echo "the single-node Slurm did not come up; its logs:"
  tail -n 20 "$work"/log/*.log
  exit 1
fi
echo "single-node Slurm up on $host (port $port)"
# Ends well before a ctest timeout would kill this script (a SIGKILL leaves no time to stop
# the daemons).
timeout "${SLURM_TEST_TIMEOUT:-480}" "$@"
