#!/usr/bin/env bash
# Runs a sharded sweep on a real, single-node Slurm cluster started on this machine: Debian's
# slurm-wlm and munge, slurmctld and slurmd as root with a throw-away configuration, a 3-task
# job array of scripts/slurm/sweep-array.sbatch and the dependent merge job of
# scripts/slurm/sweep-merge.sbatch (--dependency=afterok). It then checks the merged sweep.csv
# against the same sweep run unsharded (scripts/compare-sweep.sh) and stops the daemons.
#
# Where the machine cannot do this (not root, no apt-get to install the packages, the daemons
# do not come up) it says why and exits 0, or 1 with STRICT=1.
#
# Usage: scripts/slurm-local.sh   (TRIALS=6 by default; TOUCHFIT=path skips the build; KEEP=1
# keeps the work folder with the configuration, logs and outputs)
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
STRICT=${STRICT:-0}
TRIALS=${TRIALS:-6}

cannot() {
  echo "slurm-local: cannot run here: $*" >&2
  if [ "$STRICT" = 1 ]; then exit 1; fi
  echo "slurm-local: skipped (STRICT=1 makes this an error)" >&2
  exit 0
}

[ "$(id -u)" = 0 ] || cannot "needs root to install slurm-wlm and munge and to start slurmctld, slurmd and munged"
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  command -v apt-get >/dev/null || cannot "slurm-wlm and munge are not installed and there is no apt-get to install them"
  echo "== installing slurm-wlm and munge (apt-get)"
  if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null; }; then
    cannot "apt-get install slurm-wlm munge failed (no network or no package source?)"
  fi
fi

if [ -z "${TOUCHFIT:-}" ]; then
  echo "== building touchfit (release)"
  cargo build --release -q --bin touchfit
  TOUCHFIT="${CARGO_TARGET_DIR:-$repo/target}/release/touchfit"
fi
TOUCHFIT=$(realpath "$TOUCHFIT")
[ -x "$TOUCHFIT" ] || cannot "no touchfit binary at $TOUCHFIT"

work=$(mktemp -d /tmp/touchfit-slurm.XXXXXX)
host=$(hostname -s)
conf="$work/slurm.conf"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
}
trap cleanup EXIT

echo "== munge (key and socket in $work)"
mkdir -p "$work/munge"
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 700 "$work/munge"
chmod 400 "$work/munge/munge.key"
munged --force --foreground --key-file="$work/munge/munge.key" \
  --socket="$work/munge/munge.socket" --pid-file="$work/munge/munged.pid" \
  --log-file="$work/munge/munged.log" --seed-file="$work/munge/munge.seed" \
  >"$work/munge/munged.out" 2>&1 &
pids+=($!)
export MUNGE_SOCKET="$work/munge/munge.socket"
for _ in $(seq 50); do [ -S "$MUNGE_SOCKET" ] && break; sleep 0.1; done
[ -S "$MUNGE_SOCKET" ] || cannot "munged did not start (see $work/munge/munged.log)"

echo "== slurm.conf for one node ($host, $(nproc) CPUs)"
mkdir -p "$work/state" "$work/spool"
cat > "$conf" <<EOF
ClusterName=touchfit-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$MUNGE_SOCKET
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$conf"
slurmctld -D -i -f "$conf" >"$work/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$conf" >"$work/slurmd.out" 2>&1 &
pids+=($!)
up=0
for _ in $(seq 100); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then up=1; break; fi
  sleep 0.2
done
if [ "$up" != 1 ]; then
  tail -5 "$work/slurmctld.log" "$work/slurmd.log" "$work/slurmctld.out" "$work/slurmd.out" >&2 2>/dev/null || true
  cannot "slurmctld and slurmd did not bring the node up (logs above, in $work)"
fi
sinfo

out="$work/sweep"
mkdir -p "$out"
echo "== a 3-task array of $TRIALS trials and the dependent merge"
cd "$work"
array=$(sbatch --parsable --array=0-2 --cpus-per-task=1 \
  --export=ALL,OUT="$out",TRIALS="$TRIALS",TOUCHFIT="$TOUCHFIT" \
  "$repo/scripts/slurm/sweep-array.sbatch")
merge=$(sbatch --parsable --dependency=afterok:"$array" --kill-on-invalid-dep=yes \
  --export=ALL,OUT="$out",TOUCHFIT="$TOUCHFIT" \
  "$repo/scripts/slurm/sweep-merge.sbatch")
echo "array job $array, merge job $merge"
for _ in $(seq 1800); do
  [ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && break
  sleep 1
done
squeue
cat "$work"/touchfit-merge-"$merge".out 2>/dev/null || true
if [ ! -f "$out/merged/sweep.json" ]; then
  for f in "$work"/touchfit-*.out; do echo "--- $f" >&2; tail -5 "$f" >&2; done
  echo "slurm-local: the merge wrote no sweep.json" >&2
  exit 1
fi

echo "== the merged sweep against the same sweep unsharded"
"$TOUCHFIT" sweep --trials "$TRIALS" --seed 1 --jobs "$(nproc)" --out "$work/whole" >/dev/null
bash "$repo/scripts/compare-sweep.sh" "$out/merged/sweep.csv" "$work/whole/sweep.csv"
echo "slurm-local: passed"
cd "$repo"
if [ "${KEEP:-0}" = 1 ]; then echo "slurm-local: work folder kept: $work"; else rm -rf "$work"; fi
