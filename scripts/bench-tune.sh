#!/usr/bin/env bash
# Timed optimize run against its target: >= 2000 candidates x 3 scenarios x 2 s in < 60 s
# on 2 cores (tests/bench/tune_2000.json). Prints the run's summary line: candidates, wall time,
# candidates per second. Expects a Release build in build/ (scripts/test.sh makes one).
# It measures throughput: under the check's default gain- and delay-margin floors its
# backstepping search finds no feasible gains (optimize exits 3 and says why), which is reported
# here, not taken as a failure of the benchmark. Any other exit status is one.
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
rc=0
./build/src/hydtune optimize tests/bench/tune_2000.json --out "$out/ctl.json" --quiet \
  --threads "${THREADS:-2}" > "$out/stdout" 2> "$out/stderr" || rc=$?
grep -E "feasible|candidates" "$out/stdout" || true
case $rc in
  0) ;;
  3) echo "bench-tune: optimize exited 3 (no feasible gains for one controller):"
     sed 's/^/  /' "$out/stderr" ;;
  *) cat "$out/stderr" >&2; exit "$rc" ;;
esac
