#!/usr/bin/env bash
# Timed Monte Carlo check against its target: 1000 plants x 2 s of closed-loop backstepping
# with the observer in <= 3 s on 2 cores (tests/bench/check_1000.tune.json,
# tests/bench/check_observer.controller.json). Runs N times (default 3) and prints each run's
# wall and CPU time and the median wall time, with the load average: on a shared machine wall
# time includes waiting for a core. Expects a Release build in build/.
#   scripts/bench-check.sh [N]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-3}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
walls=()
for i in $(seq "$n"); do
  echo "load: $(cut -d' ' -f1-3 /proc/loadavg)"
  /usr/bin/time -f "%e %U %S" -o "$out/time" ./build/src/hydtune check \
    tests/bench/check_observer.controller.json --tune tests/bench/check_1000.tune.json \
    --samples 1000 --threads "${THREADS:-2}" --quiet --out "$out/check.json" > /dev/null
  read -r wall user sys < "$out/time"
  echo "run $i: ${wall} s wall, $(awk -v u="$user" -v s="$sys" 'BEGIN { print u + s }') s CPU"
  walls+=("$wall")
done
printf '%s\n' "${walls[@]}" | sort -g | awk '{a[NR]=$1} END {print "median wall: " a[int((NR+1)/2)] " s"}'
