#!/usr/bin/env bash
# Usage: scripts/sanitize.sh [LABELS]   (a ctest -L regex; default "^quick$")
# Builds everything with clang's AddressSanitizer + UndefinedBehaviorSanitizer and libFuzzer's
# coverage instrumentation (the "sanitize" preset, in build-sanitize; scripts/fuzz.sh fuzzes in
# the same tree) and runs the CTest tests with those labels under it, leaving out any labelled
# no_sanitizer (tests/tiers.cmake says why each is). The quick tier includes the fuzz corpora
# replayed through their parsers (fuzz_replay.*). Any sanitizer report aborts the process it
# happens in, which fails that test. Expects scripts/install-deps.sh to have run.
set -euo pipefail
cd "$(dirname "$0")/.."
labels="${1:-^quick$}"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cmake --preset sanitize
cmake --build build-sanitize -j2
ctest --test-dir build-sanitize -j2 --output-on-failure --timeout 1800 -L "$labels" \
  -LE no_sanitizer
