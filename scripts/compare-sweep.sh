#!/usr/bin/env bash
# Compares a sweep.csv with a reference one, trial by trial, ignoring the wall_s column (the
# last) and the order in which trials finished. Exit 0 when identical.
# Usage: scripts/compare-sweep.sh SWEEP.csv [REFERENCE.csv]
set -euo pipefail
got=$1
ref=${2:-"$(dirname "$0")/../tests/reference/sweep-200.csv"}
norm() { sed 's/,[^,]*$//' "$1" | { IFS= read -r h; echo "$h"; sort -t, -k1,1n; }; }
if diff <(norm "$ref") <(norm "$got") > /tmp/compare-sweep.diff; then
  echo "sweep.csv identical to $ref (wall_s ignored)"
else
  echo "sweep.csv differs from $ref:" >&2
  head -20 /tmp/compare-sweep.diff >&2
  exit 1
fi
