#!/usr/bin/env bash
# Refreshes the reference results that CI compares against (tests/reference/): the demo's
# demo.json and the 200-trial CI sweep's sweep.csv. Run it only when a change is meant to
# change results, and say so in the commit.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --bin touchfit
tmp=$(mktemp -d)
target/release/touchfit demo --task tasks/cradle.toml --out "$tmp/demo" --json > /dev/null
cp "$tmp/demo/demo.json" tests/reference/demo.json
target/release/touchfit sweep tasks/cradle.toml --trials 200 --max-offset-m 0.07 \
  --max-angle-deg 30 --seed 1 --out "$tmp/sweep" > /dev/null
{ head -1 "$tmp/sweep/sweep.csv"; tail -n +2 "$tmp/sweep/sweep.csv" | sort -t, -k1,1n; } \
  > tests/reference/sweep-200.csv
echo "refreshed tests/reference/demo.json and tests/reference/sweep-200.csv"
