#!/usr/bin/env bash
# Regenerates every committed output and compares it byte for byte.
#   scripts/golden.sh check  HYDTUNE_BINARY   exit 1 on any difference (CTest: golden_outputs)
#   scripts/golden.sh update HYDTUNE_BINARY   rewrite tests/golden/outputs.sha256
# Outputs: every experiment's metrics.json and run CSVs (experiments/ and experiments/examples/),
# the identify example's identified.json and the five tuned controller files (the two rig
# tunes' regeneration takes about 1 min and 30 s, the four-way tune's 35 s). The committed files
# (identified.json, experiments/tuned/*.json) are compared with what the commands give now; the
# simulation outputs, which are not committed, with the SHA-256 manifest tests/golden/outputs.sha256.
# A change that is meant to alter an output updates the manifest (or the committed file) in the
# same commit, and says why.
set -euo pipefail
mode=${1:?usage: golden.sh check|update HYDTUNE_BINARY}
bin=$(realpath "${2:?usage: golden.sh check|update HYDTUNE_BINARY}")
src=$(cd "$(dirname "$0")/.." && pwd)
manifest="$src/tests/golden/outputs.sha256"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"

"$bin" simulate "$src/experiments" --out sim --no-plots >/dev/null
"$bin" simulate "$src/experiments/examples" --out sim/examples --no-plots >/dev/null
"$bin" simulate "$src/experiments/examples/identify/rig_log.json" --out demo/rig --no-plots >/dev/null
"$bin" identify --model "$src/experiments/examples/identify/guess.json" \
  --log demo/rig/pd_measured.csv --out identified.json >/dev/null
"$bin" optimize "$src/experiments/tune_backstepping_ideal.json" --out tune_backstepping_ideal.controller.json \
  --quiet >/dev/null
"$bin" optimize "$src/experiments/examples/tune_identified_ideal.json" \
  --out tune_identified_ideal.controller.json --quiet >/dev/null
"$bin" optimize "$src/experiments/tune_backstepping.json" \
  --out tune_backstepping.controller.json --quiet >/dev/null
"$bin" optimize "$src/experiments/examples/tune_identified.json" \
  --out tune_identified.controller.json --quiet >/dev/null
"$bin" optimize "$src/experiments/tune_four_way.json" --out tune_four_way.controller.json \
  --quiet >/dev/null

status=0
same() {  # committed file, regenerated file
  if ! cmp -s "$1" "$2"; then
    echo "golden: $2 differs from the committed ${1#"$src"/}"
    status=1
  fi
}
(cd sim && find . -type f \( -name '*.csv' -o -name 'metrics.json' \) | LC_ALL=C sort |
  xargs sha256sum) > outputs.sha256
if [ "$mode" = update ]; then
  cp outputs.sha256 "$manifest"
  cp identified.json "$src/experiments/examples/identify/identified.json"
  cp tune_backstepping_ideal.controller.json tune_identified_ideal.controller.json \
    tune_backstepping.controller.json tune_identified.controller.json \
    tune_four_way.controller.json "$src/experiments/tuned/"
  echo "golden: updated $(wc -l < "$manifest") hashes, identified.json and the tuned controllers"
  exit 0
fi
if ! diff -u "$manifest" outputs.sha256; then
  echo "golden: simulation outputs differ from tests/golden/outputs.sha256 (lines above)"
  status=1
fi
same "$src/experiments/examples/identify/identified.json" identified.json
same "$src/experiments/tuned/tune_backstepping_ideal.controller.json" tune_backstepping_ideal.controller.json
same "$src/experiments/tuned/tune_identified_ideal.controller.json" tune_identified_ideal.controller.json
same "$src/experiments/tuned/tune_backstepping.controller.json" tune_backstepping.controller.json
same "$src/experiments/tuned/tune_identified.controller.json" tune_identified.controller.json
same "$src/experiments/tuned/tune_four_way.controller.json" tune_four_way.controller.json
[ $status -eq 0 ] && echo "golden: $(wc -l < outputs.sha256) simulation outputs, identified.json and 5 tuned controllers byte-identical"
exit $status
