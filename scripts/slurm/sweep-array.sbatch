#!/bin/bash
# One shard of a touchfit sweep per task of a Slurm job array: task K of an array of N runs
# `touchfit sweep --shard K/N`, the trials i with i mod N = K, into $OUT/shard-K.
#
# Submit (docs/cluster.md):
#   array=$(sbatch --parsable --array=0-$((N - 1)) --export=ALL,OUT=/shared/sweep,TRIALS=1200 \
#     scripts/slurm/sweep-array.sbatch)
#   sbatch --dependency=afterok:$array --export=ALL,OUT=/shared/sweep scripts/slurm/sweep-merge.sbatch
#
# Environment: OUT (a folder every node sees) and TRIALS are required; TOUCHFIT (the binary,
# default: touchfit on PATH), TASK (a task file; default: the built-in cradle task), SEED
# (default 1), MAX_OFFSET_M (0.07), MAX_ANGLE_DEG (30) and BINS (7) are optional. Every
# shard must get the same values: sweep-merge refuses shards of different arguments.
#
# Requeue-safe: a task that is preempted, killed or requeued reruns this same command, and
# --resume keeps the trials its sweep.csv already holds and runs only the rest (a first
# attempt with no sweep.csv simply starts).
#SBATCH --job-name=touchfit-sweep
#SBATCH --cpus-per-task=2
#SBATCH --requeue
#SBATCH --output=touchfit-sweep-%A_%a.out
set -euo pipefail
: "${OUT:?set OUT to a folder every node can write}"
: "${TRIALS:?set TRIALS to the number of trials of the whole sweep}"
: "${SLURM_ARRAY_TASK_ID:?submit this script as a job array (sbatch --array=0-N)}"
# The number of shards is the array's size; arrays must start at 0 and have no gaps.
count=${SLURM_ARRAY_TASK_COUNT:-$((SLURM_ARRAY_TASK_MAX + 1))}
task_args=()
if [ -n "${TASK:-}" ]; then task_args=("$TASK"); fi
exec "${TOUCHFIT:-touchfit}" sweep "${task_args[@]}" \
  --trials "$TRIALS" --seed "${SEED:-1}" \
  --max-offset-m "${MAX_OFFSET_M:-0.07}" --max-angle-deg "${MAX_ANGLE_DEG:-30}" \
  --bins "${BINS:-7}" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "$SLURM_ARRAY_TASK_ID/$count" \
  --out "$OUT/shard-$SLURM_ARRAY_TASK_ID" --resume
