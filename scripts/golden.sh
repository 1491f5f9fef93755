#!/usr/bin/env bash
# Regenerates every committed output and compares it byte for byte.
#   scripts/golden.sh check  HYDTUNE_BINARY [PART]   exit 1 on any difference
#   scripts/golden.sh update HYDTUNE_BINARY [PART]   rewrite the manifest and the committed files
# PART (default: all of them, one after another; update takes the tunes first):
#   simulate     every experiment's metrics.json and run CSVs (experiments/ and
#                experiments/examples/), against the SHA-256 manifest tests/golden/outputs.sha256
#   identify     the identify example's identified.json
#   tune:NAME    one tuned controller file, experiments/tuned/NAME.controller.json, from its tune
# CTest runs each part as its own test (golden.*), so ctest -j spreads them over the cores.
# The committed files (identified.json, experiments/tuned/*.json) are compared with what the
# commands give now; the simulation outputs, which are not committed, with the manifest.
# A change that is meant to alter an output updates the manifest (or the committed file) in the
# same commit, and says why. `update` optimizes first and simulates last, so the simulation
# hashes come from the regenerated tuned files (updating one part: tunes before simulate).
set -euo pipefail
usage="usage: golden.sh check|update HYDTUNE_BINARY [simulate|identify|tune:NAME]"
mode=${1:?$usage}
bin=$(realpath "${2:?$usage}")
part=${3:-all}
src=$(cd "$(dirname "$0")/.." && pwd)
manifest="$src/tests/golden/outputs.sha256"
# name of the tuned file: its tune file
declare -A tunes=(
  [tune_backstepping_ideal]="experiments/tune_backstepping_ideal.json"
  [tune_identified_ideal]="experiments/examples/tune_identified_ideal.json"
  [tune_backstepping]="experiments/tune_backstepping.json"
  [tune_identified]="experiments/examples/tune_identified.json"
  [tune_four_way]="experiments/tune_four_way.json"
)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
status=0

same() {  # committed file, regenerated file
  if ! cmp -s "$1" "$2"; then
    echo "golden: $2 differs from the committed ${1#"$src"/}"
    status=1
  fi
}
simulate() {
  "$bin" simulate "$src/experiments" --out sim --no-plots >/dev/null
  "$bin" simulate "$src/experiments/examples" --out sim/examples --no-plots >/dev/null
  (cd sim && find . -type f \( -name '*.csv' -o -name 'metrics.json' \) | LC_ALL=C sort |
    xargs sha256sum) > outputs.sha256
}
identify() {
  "$bin" simulate "$src/experiments/examples/identify/rig_log.json" --out demo/rig --no-plots \
    >/dev/null
  "$bin" identify --model "$src/experiments/examples/identify/guess.json" \
    --log demo/rig/pd_measured.csv --out identified.json >/dev/null
}
tune() {  # NAME
  [ -n "${tunes[$1]:-}" ] || { echo "golden: no tuned file '$1' (${!tunes[*]})" >&2; exit 2; }
  "$bin" optimize "$src/${tunes[$1]}" --out "$1.controller.json" --quiet >/dev/null
}

if [ "$mode" = update ]; then
  updated=()
  for name in "${!tunes[@]}"; do
    if [ "$part" = all ] || [ "$part" = "tune:$name" ]; then
      tune "$name"
      cp "$name.controller.json" "$src/experiments/tuned/"
      updated+=("$name.controller.json")
    fi
  done
  if [ "$part" = all ] || [ "$part" = identify ]; then
    identify
    cp identified.json "$src/experiments/examples/identify/identified.json"
    updated+=("identified.json")
  fi
  if [ "$part" = all ] || [ "$part" = simulate ]; then
    simulate
    cp outputs.sha256 "$manifest"
    updated+=("$(wc -l < "$manifest") simulation hashes")
  fi
  [ ${#updated[@]} -gt 0 ] || { echo "golden: unknown part '$part' ($usage)" >&2; exit 2; }
  echo "golden: updated $(IFS=,; echo "${updated[*]}" | sed 's/,/, /g')"
  exit 0
fi
[ "$mode" = check ] || { echo "$usage" >&2; exit 2; }

checked=()
if [ "$part" = all ] || [ "$part" = simulate ]; then
  simulate
  if ! diff -u "$manifest" outputs.sha256; then
    echo "golden: simulation outputs differ from tests/golden/outputs.sha256 (lines above)"
    status=1
  fi
  checked+=("$(wc -l < outputs.sha256) simulation outputs")
fi
if [ "$part" = all ] || [ "$part" = identify ]; then
  identify
  same "$src/experiments/examples/identify/identified.json" identified.json
  checked+=("identified.json")
fi
for name in "${!tunes[@]}"; do
  if [ "$part" = all ] || [ "$part" = "tune:$name" ]; then
    tune "$name"
    same "$src/experiments/tuned/$name.controller.json" "$name.controller.json"
    checked+=("$name.controller.json")
  fi
done
[ ${#checked[@]} -gt 0 ] || { echo "golden: unknown part '$part' ($usage)" >&2; exit 2; }
[ $status -eq 0 ] && echo "golden: $(IFS=,; echo "${checked[*]}" | sed 's/,/, /g') byte-identical"
exit $status
