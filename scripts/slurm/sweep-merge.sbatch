#!/bin/bash
# The merge of a sharded touchfit sweep, submitted with --dependency=afterok:<array job id>
# so that it starts once every shard of scripts/slurm/sweep-array.sbatch has succeeded.
# Writes $OUT/merged/{sweep.csv,sweep.json,success.png,sweep-args.json}, the same files an
# unsharded sweep writes; it fails, naming them, if a trial is missing or twice present, or
# if the shards were run with different arguments.
#
# Environment: OUT (the array's OUT) is required; TOUCHFIT as for the array.
#SBATCH --job-name=touchfit-merge
#SBATCH --cpus-per-task=1
#SBATCH --requeue
#SBATCH --output=touchfit-merge-%j.out
set -euo pipefail
: "${OUT:?set OUT to the OUT folder of the sweep array}"
# A requeued merge starts over: the merge is cheap and refuses to write over a sweep.csv.
rm -rf "$OUT/merged"
exec "${TOUCHFIT:-touchfit}" sweep-merge "$OUT/merged" "$OUT"/shard-*
