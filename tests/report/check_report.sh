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

# The SVG in file $1 whose text has $2 (fixed string), to stdout.
svg_with() { awk -v k="$2" 'BEGIN{RS="</svg>"} index($0, k){print; exit}' "$1"; }

# What a reader misread, checked in file $1 (the written report or the parsed DOM):
#   simulate  the legend names x alone and the metrics window on its own entry; residual motion
#             is not given for a moving (sine) reference
#   analyze   the gain margin plotted as a factor, never in dB; the phase-margin axis from 0; the
#             closed-loop peak explained (against Nyquist and the valve); the slowest pole labelled
#   optimize  the convergence plot's log axis has at least 4 tick labels; the tiny critically
#             lapped four-way tune (a decay floor no gain meets) names the pressure-sum mode,
#             says no gain moves it and suggests a floor, marks it per point, and says why its
#             convergence plot is missing
fixed_items() {
  local f=$1
  case "$kind" in
    simulate)
      grep -q "x (red: metrics window)" "$f" && fail "$f: the legend still says 'x (red: metrics window)'"
      grep -Eq '<text>metrics window [0-9.]+ - [0-9.]+ s \(red dashed\)</text>' "$f" ||
        fail "$f: no legend entry for the metrics window"
      grep -q '<text>x</text>' "$f" || fail "$f: no legend entry 'x'"
      grep -q "(moving reference)" "$f" || fail "$f: residual motion given for a sine run"
      [ "$(count "$f" '<text>reference</text>')" -ge 1 ] || fail "$f: no reference legend" ;;
    analyze)
      grep -q "gain margin \[dB\]" "$f" && fail "$f: the gain margin is still plotted in dB"
      grep -q "gain margin (factor, log scale)" "$f" || fail "$f: the gain margin axis is not a factor"
      # y tick labels are right-aligned: " 0" on the phase- and delay-margin axes (the gain
      # margin's starts at 1).
      [ "$(svg_with "$f" "gain margin (factor, log scale)" | grep -A1 'text-anchor="end"' |
        grep -Ec '>[[:space:]]*0[[:space:]]*<')" -ge 2 ] ||
        fail "$f: the phase-margin axis does not start at 0"
      grep -q "The highest closed-loop peak: " "$f" || fail "$f: the closed-loop peak is not explained"
      grep -q "of the Nyquist frequency" "$f" || fail "$f: the peak note does not compare with Nyquist"
      grep -q "natural frequency" "$f" || fail "$f: the peak note does not compare with the valve"
      grep -q "slowest: |z| 0\.[0-9]" "$f" || fail "$f: the slowest pole is not labelled" ;;
    optimize)
      local n
      n=$(svg_with "$f" "best feasible cost (log scale)" |
        grep -A1 'text-anchor="end"' | grep -Ec '>[[:space:]]*[0-9][0-9.e+-]*[[:space:]]*<')
      [ "$n" -ge 4 ] || fail "$f: the convergence plot's log axis has $n tick labels, expected >= 4" ;;
  esac
}

# optimize: a decay-rate floor no gain meets (tests/data/four_way_lapped_tune.json, about 20
# evaluations, none simulated).
decay_floor() {
  local f=$1
  grep -q "is the pressure sum p_a + p_b" "$f" || fail "$f: the slow mode is not named the pressure sum"
  grep -q "so no gain moves it" "$f" || fail "$f: it does not say that no gain moves the mode"
  grep -Eq 'a (&quot;|")min_decay_rate(&quot;|") of [0-9.]+ 1/s or lower' "$f" ||
    fail "$f: no floor suggested"
  grep -q "points at the sample rate or the" "$f" && fail "$f: still the old vague message"
  grep -q "gain-independent pressure-sum mode (no gain moves it)" "$f" ||
    fail "$f: the mode is not marked at its points"
  grep -q "plot skipped: no search found feasible gains" "$f" ||
    fail "$f: the missing convergence plot does not say why"
  return 0
}
make_decay_floor_report() {
  # No feasible gains: optimize writes its files and exits non-zero (not 2: the input is good).
  local rc=0
  "$bin" optimize "$src/tests/data/four_way_lapped_tune.json" --out lapped/ctl.json --threads 2 \
    --quiet >/dev/null 2>lapped.err || rc=$?
  [ "$rc" -ne 0 ] && [ "$rc" -ne 2 ] && [ "$rc" -lt 128 ] ||
    fail "optimize on the lapped tune exited $rc: $(tail -2 lapped.err)"
  report=lapped/ctl_report.html
}

if [ "$mode" = static ]; then
  make_report with_plots
  self_contained "$report"
  has_tables "$report"
  fixed_items "$report"
  if [ "$kind" = optimize ]; then
    saved=$report
    make_decay_floor_report
    self_contained "$report"
    decay_floor "$report"
    report=$saved
  fi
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
fixed_items dom.html
if [ "$kind" = optimize ]; then
  make_decay_floor_report
  timeout 180 "$browser" "${flags[@]}" --dump-dom "file://$tmp/$report" > dom_lapped.html \
    2>> browser.log || fail "chromium --dump-dom failed on $report: $(tail -3 browser.log)"
  decay_floor dom_lapped.html
  report=out/ctl_report.html
fi
timeout 180 "$browser" "${flags[@]}" --screenshot="$tmp/shot.png" --window-size=1200,3000 \
  "$url" 2>> browser.log >/dev/null || fail "chromium --screenshot failed: $(tail -3 browser.log)"
[ -f shot.png ] || fail "no screenshot written"
size=$(wc -c < shot.png)
[ "$size" -gt 50000 ] || fail "the screenshot is only $size bytes"
echo "report_browser.$kind: the DOM has the tables and $(count dom.html '<svg') SVGs; screenshot $size bytes"
