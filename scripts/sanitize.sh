#!/usr/bin/env bash
# Builds everything with clang's AddressSanitizer + UndefinedBehaviorSanitizer (the "asan" preset,
# in build-asan) and runs the whole CTest suite under it. Any sanitizer report aborts the process
# it happens in, which fails that test (all but the "regen" and "statistical" cases and the --free auto runs, which the Release
# suite runs).
# Expects scripts/install-deps.sh to have run.
set -euo pipefail
cd "$(dirname "$0")/.."
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cmake --preset asan
cmake --build build-asan -j2
# The "regen" cases (full worked tunes, checked in the Release suite) would hit the tunes'
# maxtime under the sanitizers' slowdown; the "statistical" sigma coverage (40 fits) and the
# --free auto runs (13 refits each, 15x slower under ASan: 15 min; the four-way one 73 s in Release)
# are run by the Release suite,
# and their code paths here by the other identify tests (the same fits, score tests and
# diagnostics, on the same generator). The 1000-plant Monte Carlo case (150 s here) is the same
# code as case.check_samples_deterministic and the other check cases, which run here. The two
# longest four-way fits (IdentifyFourWay's default free set and its freed dead volumes: 170 s and
# 140 s here) run the same residual, Jacobian and covariance code as case.identify_four_way and
# IdentifyFourWay's leakage and valve-pair fits, which run here; only the free set differs.
ctest --test-dir build-asan -j2 --output-on-failure --timeout 1800 -LE "regen|statistical" \
  -E "WrongModelTest.FreeAutoRecoversTheParameters|WrongModelTest.FreeAutoOneStepRecordsTheSequence|case.identify_wrong_model_auto|case.identify_four_way_free_auto|case.check_rig_tuned_monte_carlo|IdentifyFourWay.RecoversBetaFlowCoefficientAndFriction|IdentifyFourWay.RecoversDeadVolumesWhenFreed"
