#!/usr/bin/env bash
# The screenshots of the four report kinds in docs/ (docs/report_<kind>.png), as
# docs/file-formats.md shows them: each report made as the CTest report tests make it, rendered by
# headless Chromium.
#   scripts/report_screenshots.sh HYDTUNE_BINARY
set -euo pipefail
bin=$(realpath "${1:?usage: report_screenshots.sh HYDTUNE_BINARY}")
src=$(cd "$(dirname "$0")/.." && pwd)
browser=$(command -v chromium || command -v chromium-browser) ||
  { echo "report_screenshots: chromium is not installed (scripts/install-deps.sh)"; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Run from the source folder with relative inputs, so the reports name the files as a user's
# would (experiments/..., not this machine's absolute path); the outputs go to $tmp.
cd "$src"
"$bin" simulate experiments/fig2_sine_6hz.json --out "$tmp/sim" >/dev/null
"$bin" analyze experiments/tuned/tune_backstepping_ideal.controller.json --out "$tmp/ana" >/dev/null
mkdir -p "$tmp/opt" "$tmp/id"
"$bin" optimize tests/data/pareto_tune.json --out "$tmp/opt/ctl.json" --threads 2 --quiet >/dev/null
"$bin" simulate experiments/examples/identify/rig_log.json --out "$tmp/rig" --no-plots \
  --no-report >/dev/null
(cd "$tmp" && "$bin" identify --model "$src/experiments/examples/identify/guess.json" \
  --log rig/pd_measured.csv --out id/identified.json >/dev/null 2>&1)
for pair in simulate:sim/report.html analyze:ana/report.html optimize:opt/ctl_report.html \
            identify:id/identified_report.html; do
  kind=${pair%%:*}
  timeout 180 "$browser" --headless --no-sandbox --disable-gpu --hide-scrollbars \
    --screenshot="$src/docs/report_$kind.png" --window-size=1100,1500 \
    "file://$tmp/${pair#*:}" >/dev/null 2>&1
  echo "written: docs/report_$kind.png ($(wc -c < "$src/docs/report_$kind.png") bytes)"
done
