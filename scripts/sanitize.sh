#!/usr/bin/env bash
# Builds everything with clang's AddressSanitizer + UndefinedBehaviorSanitizer (the "asan" preset,
# in build-asan) and runs the whole CTest suite under it. Any sanitizer report aborts the process
# it happens in, which fails that test (all but the "regen" and "statistical" cases, run by the Release suite).
# Expects scripts/install-deps.sh to have run.
set -euo pipefail
cd "$(dirname "$0")/.."
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cmake --preset asan
cmake --build build-asan -j2
# The "regen" cases (full worked tunes, checked in the Release suite) would hit the tunes'
# maxtime under the sanitizers' slowdown; the "statistical" sigma coverage (40 fits) is run by
# the Release suite, and its code paths by the other identify cases here.
ctest --test-dir build-asan -j2 --output-on-failure --timeout 1800 -LE "regen|statistical"
