#!/usr/bin/env bash
# Usage: scripts/fuzz.sh [SECONDS]   (default 60)
# Builds the libFuzzer targets (the "sanitize" preset, in build-sanitize, the tree
# scripts/sanitize.sh tests in) and runs each for SECONDS.
# New corpus entries go to build-sanitize/fuzz-corpus/<target>; tests/fuzz/corpus/<target> (seeds
# and regression-* reproducers) is only read. Crash reproducers land in
# build-sanitize/fuzz-artifacts/<target>/. Exits nonzero if any target found a crash, leak, timeout
# or out-of-memory. Expects scripts/install-deps.sh to have run.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
targets=(fuzz_plant fuzz_experiment fuzz_column_map fuzz_log)

cmake --preset sanitize
cmake --build build-sanitize -j2 --target fuzz_targets

# libFuzzer reports leaks itself; UBSan must abort so libFuzzer sees the report as a crash.
export ASAN_OPTIONS=detect_leaks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
failed=()
for t in "${targets[@]}"; do
  work=build-sanitize/fuzz-corpus/$t
  artifacts=build-sanitize/fuzz-artifacts/$t
  log=build-sanitize/fuzz-logs/$t.log
  mkdir -p "$work" "$artifacts" "$(dirname "$log")"
  dict=tests/fuzz/json.dict
  [ "$t" = fuzz_log ] && dict=tests/fuzz/csv.dict
  echo "fuzz: $t for ${seconds}s (log: $log)"
  status=0
  # stdin from /dev/null: an input naming /dev/stdin as a file must not block the run.
  "build-sanitize/tests/$t" "$work" "tests/fuzz/corpus/$t" -dict="$dict" \
    -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -max_len=8192 \
    -artifact_prefix="$artifacts/" -print_final_stats=1 </dev/null >"$log" 2>&1 || status=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  if [ "$status" -ne 0 ]; then
    failed+=("$t")
    echo "fuzz: $t FAILED (exit $status) after ${execs:-?} executions; last lines of $log:"
    tail -n 60 "$log"
    echo "fuzz: reproducers in $artifacts/ -- rerun one with: build-sanitize/tests/$t FILE"
    echo "fuzz: keep one as a regression input: cp FILE tests/fuzz/corpus/$t/regression-NAME"
  else
    echo "fuzz: $t ok, ${execs:-?} executions, corpus $(ls "$work" | wc -l) new + $(ls "tests/fuzz/corpus/$t" | wc -l) seeds"
  fi
done
if [ ${#failed[@]} -ne 0 ]; then
  echo "fuzz: findings in: ${failed[*]}"
  exit 1
fi
echo "fuzz: all ${#targets[@]} targets clean"
