#!/usr/bin/env bash
# The HTML reports, one command each on small inputs:
#   check_report.sh static  KIND HYDTUNE SOURCE   the file, its tables, inline SVG; no script, no
#                                                 outside resource; with --no-plots still tables
#                                                 and a note per missing plot; --no-report: none
#   check_report.sh browser KIND HYDTUNE SOURCE   headless Chromium parses it (--dump-dom has the
#                                                 tables and the SVG) and renders a screenshot;
#                                                 exit 77 (CTest: skipped) without chromium
# KIND: simulate (experiments/fig2_sine_6hz.json), analyze (the committed tuned backstepping
# file), optimize (tests/data/pareto_tune.json, a Pareto sweep of 70 evaluations per floor),
# identify (the identification example: its rig log simulated, then fitted).
set -euo pipefail
mode=${1:?usage: check_report.sh static|browser KIND HYDTUNE SOURCE}
kind=${2:?kind}
bin=$(realpath "${3:?hydtune binary}")
src=$(realpath "${4:?source tree}")
if [ "$mode" = browser ]; then
  browser=$(command -v chromium || command -v chromium-browser || true)
  if [ -z "$browser" ]; then
    echo "report_browser.$kind: skipped: chromium is not installed (scripts/install-deps.sh)"
    exit 77
  fi
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
fail() {
  echo "report.$kind: FAIL: $*"
  exit 1
}

# Runs KIND's command into folder $1 with extra options; sets $report and $headers (the <th>
# texts the report must have) and $plots (how many inline SVGs when plots are on).
make_report() {
  local out=$1
  shift
  case "$kind" in
    simulate)
      "$bin" simulate "$src/experiments/fig2_sine_6hz.json" --out "$out" "$@" >/dev/null
      report=$out/report.html
      headers=("run" "RMS error [m]" "max error [m]" "saturation [%]" "phase lag [deg]"
               "claim" "measured" "as expected")
      plots=6 ;;
    analyze)
      "$bin" analyze "$src/experiments/tuned/tune_backstepping_ideal.controller.json" --out "$out" \
        "$@" >/dev/null
      report=$out/report.html
      headers=("point" "stable" "gain margin" "phase margin [deg]" "delay margin [s]"
               "modulus margin" "bandwidth (-3 dB) [Hz]")
      plots=4 ;;
    optimize)
      "$bin" optimize "$src/tests/data/pareto_tune.json" --out "$out/ctl.json" --threads 2 \
        --quiet "$@" >/dev/null
      report=$out/ctl_report.html
      headers=("scenario" "cost" "violation" "point" "delay margin [s]" "active (within 2 % of a floor)"
               "floor" "best cost" "found by the search of")
      plots=2 ;;
    identify)
      [ -f rig/pd_measured.csv ] ||
        "$bin" simulate "$src/experiments/examples/identify/rig_log.json" --out rig --no-plots \
          --no-report >/dev/null
      mkdir -p "$out"
      "$bin" identify --model "$src/experiments/examples/identify/guess.json" \
        --log rig/pd_measured.csv --out "$out/identified.json" "$@" >/dev/null 2>&1
      report=$out/identified_report.html
      headers=("parameter" "guess" "equation error" "identified" "&sigma;" "z against the guess"
               "x NRMSE [%]" "rows fitted" "check" "verdict" "step sigma" "significant")
      plots=3 ;;
    *) fail "unknown kind $kind" ;;
  esac
}

# The file is there and self-contained: no script, nothing from outside.
self_contained() {
  local f=$1
  [ -s "$f" ] || fail "$f was not written"
  grep -qi '<script' "$f" && fail "$f has a <script>"
  grep -Eiq '(src|href)[[:space:]]*=[[:space:]]*["'"'"']?[[:space:]]*(https?:|//)' "$f" &&
    fail "$f references an outside resource (src=/href=)"
  grep -Eiq 'url\([[:space:]]*["'"'"']?[[:space:]]*(https?:|//)' "$f" && fail "$f has an outside url()"
  grep -qi '@import' "$f" && fail "$f has an @import"
  grep -Eiq 'https?://' "$f" && fail "$f names an http(s) address"
  grep -q '<style>' "$f" || fail "$f has no style block"
  return 0
}

has_tables() {
  local f=$1 h
  for h in "${headers[@]}"; do
    # A parsed DOM writes the entities as characters.
    [ "$f" = dom.html ] && h=${h//&sigma;/σ}
    grep -qF "<th>$h</th>" "$f" || fail "$f has no table column '$h'"
  done
}

count() { grep -o "$2" "$1" | wc -l; }

if [ "$mode" = static ]; then
  make_report with_plots
  self_contained "$report"
  has_tables "$report"
  n=$(count "$report" '<svg')
  if command -v gnuplot >/dev/null; then
    [ "$n" -ge "$plots" ] || fail "$report inlines $n SVGs, expected at least $plots"
    grep -q '<?xml' "$report" && fail "$report keeps an XML prolog"
  fi
  # Plots off: the same tables, and a note where each plot would be.
  make_report no_plots --no-plots
  self_contained "$report"
  has_tables "$report"
  m=$(count "$report" 'Plot not drawn')
  [ "$m" -ge "$plots" ] || fail "$report (--no-plots) has $m notes for $plots missing plots"
  grep -q 'no-plots was given' "$report" || fail "$report does not say why the plots are missing"
  # No report.
  make_report no_report --no-report
  [ -e "$report" ] && fail "--no-report wrote $report"
  echo "report.$kind: $(wc -c < with_plots/"${report#no_report/}") bytes, ${#headers[@]} columns" \
    "and $n inline SVGs; --no-plots: $m notes; --no-report: none"
  exit 0
fi

# browser
make_report out
self_contained "$report"
url="file://$tmp/$report"
flags=(--headless --disable-gpu --no-sandbox --user-data-dir="$tmp/profile" --no-first-run
       --hide-scrollbars)
timeout 180 "$browser" "${flags[@]}" --dump-dom "$url" > dom.html 2> browser.log ||
  fail "chromium --dump-dom failed: $(tail -3 browser.log)"
grep -q '<table' dom.html || fail "the parsed DOM has no table"
has_tables dom.html
[ "$(count dom.html '<svg')" -ge "$plots" ] || fail "the parsed DOM has fewer than $plots SVGs"
grep -q '<script' dom.html && fail "the parsed DOM has a script"
timeout 180 "$browser" "${flags[@]}" --screenshot="$tmp/shot.png" --window-size=1200,3000 \
  "$url" 2>> browser.log >/dev/null || fail "chromium --screenshot failed: $(tail -3 browser.log)"
[ -f shot.png ] || fail "no screenshot written"
size=$(wc -c < shot.png)
[ "$size" -gt 50000 ] || fail "the screenshot is only $size bytes"
echo "report_browser.$kind: the DOM has the tables and $(count dom.html '<svg') SVGs; screenshot $size bytes"
