#!/usr/bin/env bash
# Documented log-grid search for the PD baseline (until `hydtune optimize` exists): every
# (kp, kd) on a 13 x 13 log grid, kp in [0.03, 3], kd in [1e-5, 1e-2] s, run as one experiment
# with the settings of EXPERIMENT; prints the grid point with the least rms_error_m.
# usage: scripts/pd_grid.sh experiments/fig2_sine_6hz.json [hydtune binary]
set -euo pipefail
exp=$1
bin=${2:-build/src/hydtune}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
abs_exp=$(cd "$(dirname "$exp")" && pwd)/$(basename "$exp")
runs=""
for i in $(seq 0 12); do
  kp=$(awk -v i="$i" 'BEGIN { printf "%.6g", 0.03 * 10 ^ (2 * i / 12) }')
  for j in $(seq 0 12); do
    kd=$(awk -v j="$j" 'BEGIN { printf "%.6g", 1e-5 * 10 ^ (3 * j / 12) }')
    runs+="${runs:+,}{\"name\":\"pd_${i}_${j}\",\"controller\":{\"type\":\"pd\",\"kp\":$kp,\"kd\":$kd}}"
  done
done
# The experiment's own settings, with its runs and claims replaced by the grid.
sed -n '1,/"runs"/p' "$abs_exp" | sed '$d' | grep -v '"claims"' > "$tmp/grid.json"
plant_dir=$(dirname "$abs_exp")
sed -i "s|\"plant\": \"\\([^/\"][^\"]*\\)\"|\"plant\": \"$plant_dir/\\1\"|" "$tmp/grid.json"
echo "  \"runs\": [ $runs ] }" >> "$tmp/grid.json"
"$bin" simulate "$tmp/grid.json" --out "$tmp/out" --no-plots > "$tmp/log.txt" || {
  cat "$tmp/log.txt"; exit 1; }
grep -E '^pd_' "$tmp/log.txt" | sort -g -k3 | head -5 | while read -r name _ rms _; do
  i=${name#pd_}; i=${i%_*}; j=${name##*_}
  awk -v i="$i" -v j="$j" -v r="$rms" 'BEGIN { printf "kp %.6g  kd %.6g  rms_error_m %s\n",
    0.03 * 10 ^ (2 * i / 12), 1e-5 * 10 ^ (3 * j / 12), r }'
done
