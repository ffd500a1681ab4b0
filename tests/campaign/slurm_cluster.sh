#!/usr/bin/env bash
# A throw-away single-node Slurm cluster on localhost, for the campaign's Slurm test:
#
#   tests/campaign/slurm_cluster.sh start DIR   # prints `export SLURM_CONF=DIR/slurm.conf`
#   tests/campaign/slurm_cluster.sh stop DIR
#
# Everything lives in DIR: a private munged (own key and socket), slurmctld and slurmd with a
# minimal slurm.conf (no accounting, no cgroups, partition "ci" with this machine's CPUs and
# memory, free ports). Needs root (slurmd launches jobs as their user) and Debian's
# slurm-wlm and munge packages. `stop` ends only the daemons `start` started (by their PIDs).
# Exit status 77 when this machine cannot run it (the reason on stderr).
set -euo pipefail
cmd=${1:?usage: slurm_cluster.sh start|stop DIR}
dir=${2:?usage: slurm_cluster.sh start|stop DIR}

skip() { echo "slurm_cluster.sh: cannot run a local Slurm here: $*" >&2; exit 77; }

stop() {
  for d in slurmd slurmctld munged; do
    if [ -f "$dir/$d.pid" ]; then
      pid=$(cat "$dir/$d.pid")
      if kill -0 "$pid" 2>/dev/null; then
        kill "$pid" 2>/dev/null || true
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -0 "$pid" 2>/dev/null && kill -9 "$pid" 2>/dev/null || true
      fi
      rm -f "$dir/$d.pid"
    fi
  done
}

port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }

start() {
  [ "$(id -u)" = 0 ] || skip "not root (slurmd must run as root to launch jobs)"
  for b in munged munge slurmctld slurmd sbatch sinfo; do
    command -v "$b" >/dev/null 2>&1 || PATH=$PATH:/usr/sbin:/sbin
    command -v "$b" >/dev/null 2>&1 || skip "$b not found (install Debian's slurm-wlm and munge: apt-get install -y slurm-wlm munge)"
  done
  mkdir -p "$dir/spool" "$dir/state" "$dir/log"
  chmod 711 "$dir"
  # munge: a private daemon with its own key and socket
  dd if=/dev/urandom of="$dir/munge.key" bs=1 count=1024 2>/dev/null
  chmod 600 "$dir/munge.key"
  munged --force --socket="$dir/munge.sock" --key-file="$dir/munge.key" \
    --pid-file="$dir/munged.pid" --log-file="$dir/log/munged.log" --seed-file="$dir/munged.seed" \
    || skip "munged did not start (see $dir/log/munged.log)"
  munge -S "$dir/munge.sock" -n | unmunge -S "$dir/munge.sock" >/dev/null \
    || { stop; skip "munge does not work (see $dir/log/munged.log)"; }
  # ports: two free ones above 20000
  ctl="" d=""
  for p in $(seq $((20000 + $$ % 20000)) $((20000 + $$ % 20000 + 200))); do
    if port_free "$p"; then
      if [ -z "$ctl" ]; then ctl=$p; elif [ -z "$d" ]; then d=$p; break; fi
    fi
  done
  [ -n "$d" ] || { stop; skip "no free ports"; }
  host=$(hostname -s)
  cpus=$(nproc)
  mem=$(awk '/MemTotal/ {printf "%d", $2 / 1024 * 0.8}' /proc/meminfo)
  cat > "$dir/slurm.conf" <<CONF
ClusterName=ldpmkit-ci
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge.sock
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
SlurmctldPort=$ctl
SlurmdPort=$d
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmdSpoolDir=$dir/spool
StateSaveLocation=$dir/state
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=ci Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF="$dir/slurm.conf"
  slurmctld || { stop; skip "slurmctld did not start (see $dir/log/slurmctld.log)"; }
  slurmd || { stop; skip "slurmd did not start (see $dir/log/slurmd.log)"; }
  for _ in $(seq 150); do
    state=$(sinfo -h -N -o '%t' 2>/dev/null | head -1 || true)
    case "$state" in idle|mix|alloc) echo "export SLURM_CONF=$dir/slurm.conf"; return 0 ;; esac
    sleep 0.2
  done
  echo "slurm_cluster.sh: the node did not become idle (state '${state:-none}'); logs:" >&2
  tail -n 5 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 || true
  stop
  exit 1
}

case "$cmd" in
  start) start ;;
  stop) stop ;;
  *) echo "usage: slurm_cluster.sh start|stop DIR" >&2; exit 2 ;;
esac
