#!/usr/bin/env bash
# A throwaway single-node Slurm cluster on this machine, for trying and testing the slurm engine:
#   slurm-local.sh DIR [--cpus N] -- COMMAND [ARG...]
# starts munged (its own key and socket), slurmctld and slurmd in the foreground under DIR (a new
# or empty folder; config, state, spool and logs go there), runs COMMAND with SLURM_CONF set, then
# cancels what is left in the queue, stops the daemons and exits with COMMAND's status. Nothing
# is installed or left running; DIR keeps the logs. Needs root (slurmd starts the jobs) and
# Debian's slurm-wlm and munge. The controller and node listen on two free ports of 127.0.0.1.
set -u
usage() { echo "usage: slurm-local.sh DIR [--cpus N] -- COMMAND [ARG...]" >&2; exit 2; }
(( $# >= 3 )) || usage
args=("$@")
dir=$1; shift
cpus=$(nproc)
while (( $# )) && [[ $1 != -- ]]; do
  case $1 in
    --cpus) [[ ${2:-} =~ ^[1-9][0-9]*$ ]] || usage; cpus=$2; shift 2;;
    *) usage;;
  esac
done
[[ ${1:-} == -- ]] || usage; shift
(( $# )) || usage
for prog in munged slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
  command -v "$prog" > /dev/null || { echo "slurm-local: $prog is not installed (Debian: slurm-wlm munge)" >&2; exit 3; }
done
[[ $(id -u) == 0 ]] || { echo "slurm-local: needs root (slurmd runs the jobs as their user)" >&2; exit 3; }
# slurmd 22.05 does not start without a cgroup filesystem at /sys/fs/cgroup (its cgroup plugin
# initialises even with proctrack/pgid and task/none). A booted system has one; a chroot may not:
# there the cluster runs in a mount namespace of its own, over an empty named hierarchy that no
# controller uses, so nothing outside it changes. Only the mount holding /sys/fs/cgroup is made
# private (in the namespace): unshare's default, all of /, fails in a chroot, whose / is not a
# mount point ("cannot change root filesystem propagation"). A mount still shared would carry
# ours out to the host, so without private it stops.
case $(stat -fc %T /sys/fs/cgroup 2> /dev/null) in
  tmpfs|cgroup2fs) ;;
  sysfs)
    if [[ -z ${HYQ_SLURM_LOCAL_NS:-} ]]; then
      exec env HYQ_SLURM_LOCAL_NS=1 unshare --mount --propagation unchanged -- "$0" "${args[@]}"
    fi
    holder=$(findmnt -n -o TARGET --target /sys/fs/cgroup) && mount --make-rprivate "$holder" &&
      [[ $(findmnt -n -o PROPAGATION --target /sys/fs/cgroup) == private ]] ||
      { echo "slurm-local: cannot make ${holder:-the mount of /sys/fs/cgroup} private in a namespace: not mounting over it" >&2; exit 3; }
    { mount -t tmpfs -o mode=755 hyq-slurm-local /sys/fs/cgroup && mkdir /sys/fs/cgroup/systemd &&
      mount -t cgroup -o none,name=systemd hyq-slurm-local /sys/fs/cgroup/systemd; } ||
      { echo "slurm-local: no cgroup filesystem at /sys/fs/cgroup, and mounting one failed" >&2; exit 3; }
    ;;
  *) echo "slurm-local: no /sys/fs/cgroup (is /sys mounted?): slurmd needs one" >&2; exit 3;;
esac
mkdir -p "$dir" || exit 3
dir=$(cd "$dir" && pwd)
if [[ -n $(ls -A "$dir") ]]; then echo "slurm-local: $dir is not empty" >&2; exit 3; fi

# munged refuses a key readable by others, and a socket that others cannot reach: every folder
# above it must be open to all, which DIR (often under a mktemp -d, mode 700) may not be; so the
# socket gets a folder of its own in /tmp.
mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log"
chmod 700 "$dir/munge"
head -c 1024 /dev/urandom > "$dir/munge/munge.key" && chmod 400 "$dir/munge/munge.key"
sockdir=$(mktemp -d /tmp/hyq-slurm-local.XXXXXX) && chmod 755 "$sockdir" || exit 3
sock=$sockdir/munge.sock

# leftovers DIR: pids of processes with a file open under DIR, other than this shell.
leftovers() {
  find /proc/[0-9]*/fd -lname "$1/*" 2> /dev/null | cut -d/ -f3 | sort -u | grep -vx "$$"
}
pids=()
ctld_started=0
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  if (( ctld_started )); then
    export SLURM_CONF=$dir/slurm.conf
    scancel --quiet --partition=hyq 2> /dev/null
    for _ in $(seq 50); do [[ -z $(squeue -h 2> /dev/null) ]] && break; sleep 0.2; done
  fi
  local p
  for p in "${pids[@]}"; do kill -TERM "$p" 2> /dev/null; done
  for _ in $(seq 50); do
    local alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2> /dev/null && alive=1; done
    (( alive )) || break
    sleep 0.2
  done
  for p in "${pids[@]}"; do kill -KILL "$p" 2> /dev/null; done
  wait 2> /dev/null
  # A job step daemon (slurmstepd) detaches from slurmd; it keeps slurmd's log open, so
  # processes with a file open under DIR are this cluster's (normally none: the queue was empty).
  local left
  left=$(leftovers "$dir")
  for p in $left; do kill -KILL "$p" 2> /dev/null; done
  rm -rf "$sockdir"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

free_port() { /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
ctld_port=$(free_port); slurmd_port=$(free_port)
while [[ $slurmd_port == "$ctld_port" ]]; do slurmd_port=$(free_port); done
host=$(hostname -s)
cat > "$dir/slurm.conf" <<EOF
# Generated by tools/campaign/slurm-local.sh: one node, this machine, root, no accounting.
ClusterName=hyqlocal
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/pgid
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
MailProg=/bin/true
SchedulerType=sched/backfill
# Schedule as soon as something changes (the default waits 2 s between passes).
SchedulerParameters=sched_min_interval=100000,batch_sched_delay=0
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MinJobAge=30
KillWait=5
NodeName=hyqnode NodeHostname=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=hyq Nodes=hyqnode Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$dir/slurm.conf

munged -F --socket="$sock" --key-file="$dir/munge/munge.key" --pid-file="$dir/munge/munged.pid" \
  --log-file="$dir/log/munged.log" --seed-file="$dir/munge/munged.seed" > "$dir/log/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [[ -S $sock ]] && break; sleep 0.1; done
[[ -S $sock ]] || { echo "slurm-local: munged did not start (see $dir/log/munged.log)" >&2; exit 3; }
slurmctld -D -f "$SLURM_CONF" > "$dir/log/slurmctld.out" 2>&1 &
pids+=($!); ctld_started=1
slurmd -D -f "$SLURM_CONF" -N hyqnode > "$dir/log/slurmd.out" 2>&1 &
pids+=($!)
state=
for _ in $(seq 150); do
  state=$(sinfo -h -n hyqnode -o %T 2> /dev/null)
  [[ $state == idle ]] && break
  sleep 0.2
done
if [[ $state != idle ]]; then
  echo "slurm-local: the node did not come up (state '${state}'); logs in $dir/log:" >&2
  tail -n 5 "$dir"/log/* >&2
  exit 3
fi
"$@"
