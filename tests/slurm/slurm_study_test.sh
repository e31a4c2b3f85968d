#!/bin/bash
# End-to-end test of a study on a real Slurm: starts a one-node cluster from Debian's packages
# (munged, slurmctld, slurmd on this machine, a generated slurm.conf, every file in a temporary
# folder), submits the study as an array of 3 shards and the merge job that depends on it
# (scripts/slurm/submit), waits, and checks that the merged study.json equals the unsharded
# run's, byte for byte. Every daemon it started is stopped and the folder removed, whatever
# happens.
#   tests/slurm/slurm_study_test.sh SOURCE_DIR NULLSPACE_BINARY
set -euo pipefail
root=$1 binary=$2
if [[ $(id -u) != 0 ]]; then
  echo "skipped: slurmd launches jobs as root only (run the test as root)"
  exit 77
fi
for tool in munged slurmctld slurmd sbatch squeue sinfo; do
  command -v "$tool" >/dev/null || { echo "error: $tool not found (Debian packages munge and slurm-wlm)" >&2; exit 1; }
done
tmp=$(mktemp -d /tmp/nullspace-slurm.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
  done
  rm -rf "$tmp"
}
trap cleanup EXIT

# munge with its own key and socket.
mkdir -p "$tmp/munge" "$tmp/log"
chmod 700 "$tmp/munge"
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
munged --foreground --force --key-file="$tmp/munge/munge.key" --socket="$tmp/munge/munge.sock" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munge/munged.log" --seed-file="$tmp/munge/munged.seed" \
  2>>"$tmp/munge/munged.stderr" &
pids+=($!)
for _ in $(seq 100); do [[ -S $tmp/munge/munge.sock ]] && break; sleep 0.1; done
[[ -S $tmp/munge/munge.sock ]] || { echo "error: munged did not start" >&2; cat "$tmp/munge/munged.log" >&2; exit 1; }

# Two free ports for the daemons.
read -r port_ctld port_d < <(python3 -c '
import socket
s=[socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1",0))
print(*[x.getsockname()[1] for x in s])')
host=$(hostname -s)
cpus=$(nproc)
mkdir -p "$tmp/state" "$tmp/spool"
cat > "$tmp/slurm.conf" <<CONF
ClusterName=nullspace-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port_ctld
SlurmdPort=$port_d
SlurmUser=$(id -un)
SlurmdUser=$(id -un)
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/munge.sock
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$tmp/slurm.conf
slurmctld -D -i -f "$SLURM_CONF" 2>>"$tmp/log/slurmctld.stderr" &
pids+=($!)
slurmd -D -f "$SLURM_CONF" 2>>"$tmp/log/slurmd.stderr" &
pids+=($!)
ok=0
for _ in $(seq 200); do
  if sinfo -h -o '%t' 2>/dev/null | grep -Eq '^(idle|mix|alloc)'; then ok=1; break; fi
  sleep 0.2
done
if [[ $ok != 1 ]]; then
  echo "error: the Slurm node did not come up" >&2
  tail -20 "$tmp/log/slurmctld.log" "$tmp/log/slurmd.log" >&2 || true
  exit 1
fi

# The study: planar 4R, 6 problems, 3 shards.
cat > "$tmp/spec.yaml" <<SPEC
name: slurm
seed: 2
robot: {urdf: $root/models/urdf/planar4r.urdf}
families: {surprise: 3, crossing: 2, trap: 1}
strategies: [global, hybrid]
methods: {kinematic: [exact]}
time_limit: 10
SPEC
"$binary" study "$tmp/spec.yaml" -o "$tmp/whole" 2>/dev/null >/dev/null
NULLSPACE=$binary "$root/scripts/slurm/submit" "$tmp/spec.yaml" "$tmp/sharded" 3
for _ in $(seq 600); do
  [[ -z $(squeue -h -o '%i' 2>/dev/null) ]] && break
  sleep 0.5
done
if [[ -n $(squeue -h -o '%i') ]]; then
  echo "error: the jobs did not finish within 5 minutes" >&2
  squeue >&2
  exit 1
fi
if ! cmp "$tmp/whole/study.json" "$tmp/sharded/study.json"; then
  echo "error: the merged study differs from the unsharded one" >&2
  ls "$tmp/sharded" >&2
  cat "$tmp/sharded"/*.out >&2 || true
  exit 1
fi
shards=$(ls "$tmp/sharded"/nullspace-study-*_*.out | wc -l)
[[ $shards == 3 ]] || { echo "error: expected 3 array tasks' logs, found $shards" >&2; exit 1; }
echo "slurm: 3 array tasks and the merge job gave the unsharded study.json"
