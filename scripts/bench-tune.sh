#!/usr/bin/env bash
# Timed optimize run for the issue's target: >= 2000 candidates x 3 scenarios x 2 s in < 60 s
# on 2 cores (tests/bench/tune_2000.json). Prints the run's summary line: candidates, wall time,
# candidates per second. Expects a Release build in build/ (scripts/test.sh makes one).
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
./build/src/hydtune optimize tests/bench/tune_2000.json --out "$out/ctl.json" --quiet \
  --threads "${THREADS:-2}" | grep -E "feasible|candidates"
