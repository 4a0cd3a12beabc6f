#!/usr/bin/env bash
# Compares a sweep.csv with a reference one, trial by trial and column by column (by name),
# ignoring wall_s and the order in which trials finished. A sweep of fewer trials (same seed
# and ranges) is compared on the trials it has.
#
#   scripts/compare-sweep.sh [--verdicts-may-change] SWEEP.csv [REFERENCE.csv]
#
# By default every column both files have must agree (exit 1 otherwise). With
# --verdicts-may-change (after a change of the scoring, before the reference is refreshed)
# only the execution columns must agree; the verdict columns (seated_*, breakdown, and the
# failure texts of runs that completed every step) may differ, and each change is listed with
# the counts of seated runs before and after. A new column seated_before_release_* must then
# equal the reference's seated_* (the pre-release score is the old verdict). Columns that
# only one file has are named and not compared.
set -euo pipefail
verdicts=0
if [ "${1:-}" = "--verdicts-may-change" ]; then
  verdicts=1
  shift
fi
got=$1
ref=${2:-"$(dirname "$0")/../tests/reference/sweep-200.csv"}
awk -v verdicts="$verdicts" -v refname="$ref" -v gotname="$got" '
# Splits one CSV line into f[1..n] (quoted fields may hold commas and doubled quotes).
function split_csv(line, f,    n, i, c, q, cur) {
  n = 0; cur = ""; q = 0
  for (i = 1; i <= length(line); i++) {
    c = substr(line, i, 1)
    if (q) {
      if (c == "\"") {
        if (substr(line, i + 1, 1) == "\"") { cur = cur "\""; i++ } else q = 0
      } else cur = cur c
    } else if (c == "\"") q = 1
    else if (c == ",") { f[++n] = cur; cur = "" }
    else cur = cur c
  }
  f[++n] = cur
  return n
}
function seat_text(v) { return v == "" || v ~ /^jammed: / || v ~ /^not seated: / }
function verdict_column(name) {
  return name ~ /^seated_(estimation|nominal)$/ || name == "breakdown"
}
FNR == 1 {
  file++
  n = split_csv($0, h)
  for (i = 1; i <= n; i++) { col[file, i] = h[i]; idx[file, h[i]] = i }
  ncol[file] = n
  next
}
{
  n = split_csv($0, f)
  t = f[idx[file, "trial"]]
  seen[file, t] = 1
  if (file == 1) trials_ref[t] = 1; else trials_got[t] = 1
  for (i = 1; i <= n; i++) cell[file, t, col[file, i]] = f[i]
}
END {
  for (i = 1; i <= ncol[1]; i++) if (!((2, col[1, i]) in idx)) only_ref = only_ref " " col[1, i]
  for (i = 1; i <= ncol[2]; i++) if (!((1, col[2, i]) in idx)) only_got = only_got " " col[2, i]
  if (only_ref != "") print "columns only in " refname ":" only_ref
  if (only_got != "") print "columns only in " gotname ":" only_got
  bad = 0; changed = 0; compared = 0
  for (t in trials_got) if (!(t in trials_ref)) { print "trial " t " is not in " refname; bad++ }
  missing = 0
  for (t in trials_ref) if (!(t in trials_got)) missing++
  for (t in trials_got) {
    if (!(t in trials_ref)) continue
    compared++
    for (i = 1; i <= ncol[1]; i++) {
      c = col[1, i]
      if (c == "wall_s" || !((2, c) in idx)) continue
      a = cell[1, t, c]; b = cell[2, t, c]
      if (a == b) continue
      is_verdict = verdict_column(c) || (c ~ /^failure_/ && seat_text(a) && seat_text(b))
      if (verdicts && is_verdict) {
        printf "trial %s: %s %s -> %s\n", t, c, (a == "" ? "(empty)" : a), (b == "" ? "(empty)" : b)
        changed++
      } else {
        printf "trial %s: %s differs: %s against %s\n", t, c, b, a
        bad++
      }
    }
    if (verdicts) for (m = 0; m < 2; m++) {
      mode = (m == 0 ? "estimation" : "nominal")
      if ((2, "seated_before_release_" mode) in idx && \
          cell[2, t, "seated_before_release_" mode] != cell[1, t, "seated_" mode]) {
        printf "trial %s: seated_before_release_%s = %s, but the reference seated_%s = %s\n", \
          t, mode, cell[2, t, "seated_before_release_" mode], mode, cell[1, t, "seated_" mode]
        bad++
      }
    }
  }
  for (m = 0; m < 2; m++) {
    mode = (m == 0 ? "estimation" : "nominal")
    before = 0; after = 0
    for (t in trials_got) if (t in trials_ref) {
      before += (cell[1, t, "seated_" mode] == "true")
      after += (cell[2, t, "seated_" mode] == "true")
    }
    counts = counts sprintf("seated %s: %d -> %d of %d; ", mode, before, after, compared)
  }
  if (missing > 0) print missing " trials of " refname " are not in " gotname " (not compared)"
  if (bad > 0) {
    print "sweep.csv differs from " refname " in " bad " places (" counts "wall_s ignored)" > "/dev/stderr"
    exit 1
  }
  if (changed > 0) print compared " trials: execution identical to " refname "; " changed " verdict changes (" counts "wall_s ignored)"
  else print compared " trials identical to " refname " (wall_s ignored)"
}' "$ref" "$got"
