#!/usr/bin/env bash
# Usage: scripts/test.sh [--full]
# The README's second command. Installs the dependencies, builds in Release (no benchmarks) and
# runs the quick and slow test tiers; then builds the sanitizer tree (ASan + UBSan, which also
# holds the fuzzers) and runs the quick tier under it, fuzz corpora replayed included.
#   --full   every tier in Release (adds statistical, regen and browser), the benchmarks built,
#            quick and slow under the sanitizers, and 20 s of libFuzzer per parser. .ci/run.
# Tiers: tests/tiers.cmake and docs/testing.md (what each holds, how long each takes).
set -euo pipefail
cd "$(dirname "$0")/.."
full=0
case "${1:-}" in
  "") ;;
  --full) full=1 ;;
  *) echo "usage: scripts/test.sh [--full]" >&2; exit 2 ;;
esac
# ccache (installed below) keys on paths relative to the tree, so a second clone hits the cache.
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true
bash scripts/install-deps.sh
if [ "$full" -eq 1 ]; then
  cmake --preset release -DHYDTUNE_BENCHMARKS=ON
  cmake --build build -j2
  ctest --test-dir build -j2 --output-on-failure --timeout 900
  bash scripts/sanitize.sh '^(quick|slow)$'
  bash scripts/fuzz.sh 20
else
  cmake --preset test
  cmake --build build -j2
  ctest --test-dir build -j2 --output-on-failure --timeout 900 -L '^(quick|slow)$'
  bash scripts/sanitize.sh '^quick$'
fi
