#!/usr/bin/env bash
# slurm-local.sh — a real one-node Slurm on this machine, for rcac-sweep --slurm's tests and for a user who wants to
# try it: munged, slurmctld and slurmd started directly (no systemd), with a configuration written for this machine
# (its node line from `slurmd -C`, proctrack/linuxproc, no accounting daemon but job completion records, which
# `sacct --completion` reads), everything under one folder.
#   tools/slurm-local.sh start DIR     # prints the SLURM_CONF to export; always a clean start (no old jobs)
#   tools/slurm-local.sh stop DIR      # the daemons and every process of the jobs they ran
# Never touches /etc: the key, the sockets, the state and the logs live in DIR. Never stops a process that is not
# this folder's daemon or one of its jobs' (found by the SLURM_CONF and SLURM_JOB_ID in its environment). Needs Debian's slurmctld, slurmd,
# slurm-client and munge (tools/setup.sh installs them). Ports 16817/16818 unless RCAC_SLURM_PORT sets the first.
set -euo pipefail
export PATH="$PATH:/usr/sbin:/sbin"  # Debian puts munged, slurmctld and slurmd there
cmd=${1:-}; dir=${2:-}
[ -n "$cmd" ] && [ -n "$dir" ] || { echo "usage: $0 start|stop DIR" >&2; exit 2; }
for b in munged slurmctld slurmd sbatch; do
  command -v "$b" >/dev/null || { echo "slurm-local: $b is not installed (tools/setup.sh installs slurm and munge)" >&2; exit 3; }
done
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
conf="$dir/slurm.conf"

# The processes of this Slurm's jobs: slurmstepd and everything a job started, even those that outlived their
# parent (an orphaned rcac-train is reparented away from slurmstepd) — each carries our SLURM_CONF in its environment,
# and the jobs' own processes SLURM_JOB_ID too. This script and its callers are left out.
job_pids() {
  local f p
  { grep -lzx "SLURM_CONF=$conf" /proc/[0-9]*/environ 2>/dev/null || true; } | while IFS= read -r f; do
    p=${f#/proc/}; p=${p%/environ}
    [ "$p" = "$$" ] && continue
    if [ "$(cat /proc/"$p"/comm 2>/dev/null)" = slurmstepd ] || grep -qz '^SLURM_JOB_ID=' "$f" 2>/dev/null; then
      echo "$p"
    fi
  done
}

# SIGTERM, then SIGKILL after KillWait's 30 s (and a little): a cell stopping writes its checkpoint and replay first.
stop_jobs() {
  local pids
  pids=$(job_pids)
  [ -n "$pids" ] || return 0
  kill -TERM $pids 2>/dev/null || true
  for _ in $(seq 350); do
    pids=$(job_pids)
    [ -n "$pids" ] || return 0
    sleep 0.1
  done
  kill -KILL $pids 2>/dev/null || true
}

stop() {
  for p in slurmd slurmctld munged; do
    if [ -f "$dir/$p.pid" ]; then
      pid=$(cat "$dir/$p.pid")
      # Only the daemon this folder started (a stale pid file may name another process by now).
      [ "$(cat /proc/"$pid"/comm 2>/dev/null)" = "$p" ] || { rm -f "$dir/$p.pid"; continue; }
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null || true
      rm -f "$dir/$p.pid"
    fi
  done
  stop_jobs
}

case "$cmd" in
  stop) stop; exit 0 ;;
  start) ;;
  *) echo "usage: $0 start|stop DIR" >&2; exit 2 ;;
esac

stop
# A clean start: no job of an earlier start reloaded (it would find the node busy with processes gone).
rm -rf "$dir/state" "$dir/spool"
port=${RCAC_SLURM_PORT:-16817}
host=$(hostname -s)
mkdir -p "$dir/state" "$dir/spool" "$dir/log"
chmod 700 "$dir"
[ -f "$dir/munge.key" ] || { head -c 1024 /dev/urandom > "$dir/munge.key"; chmod 400 "$dir/munge.key"; }
munged --force --socket="$dir/munge.sock" --key-file="$dir/munge.key" --pid-file="$dir/munged.pid" \
  --log-file="$dir/log/munged.log" --seed-file="$dir/munged.seed"
# The node line as slurmd sees this machine (a mismatch drains the node); a little memory kept back.
node=$(slurmd -C | head -1 | sed -E "s/NodeName=[^ ]+/NodeName=$host/")
mem=$(echo "$node" | sed -E 's/.*RealMemory=([0-9]+).*/\1/')
node=$(echo "$node" | sed -E "s/RealMemory=[0-9]+/RealMemory=$((mem * 95 / 100))/")
cat > "$conf" <<CONF
# Written by tools/slurm-local.sh for this machine: one node, one partition, no accounting.
ClusterName=rcac-local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=$(id -un)
AuthType=auth/munge
AuthInfo=socket=$dir/munge.sock
CredType=cred/munge
SlurmctldPort=$port
SlurmdPort=$((port + 1))
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.txt
JobRequeue=1
MaxArraySize=10001
InactiveLimit=0
MinJobAge=300
KillWait=30
SlurmctldTimeout=30
SlurmdTimeout=30
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=local Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$conf"
slurmctld -i
slurmd
for _ in $(seq 100); do
  if sinfo -h -o %t 2>/dev/null | grep -qx idle; then echo "export SLURM_CONF=$conf"; exit 0; fi
  sleep 0.2
done
echo "slurm-local: the node did not come up idle; see $dir/log/" >&2
sinfo >&2 || true
exit 1
