#!/usr/bin/env bash
# Whole-process timing of `hydtune simulate` on the 10 s PD benchmark (tests/bench/pd_10s*.json:
# start, read, simulate, write the run CSV and metrics.json; no plots, no report page), against
# the SciPy prototype of the same work (scripts/scipy_prototype.py).
#   scripts/bench-simulate.sh [HYDTUNE_BINARY] [N]      (defaults: build/src/hydtune, 7)
# Each path runs N times (the prototype SCIPY_N times on each core, default N), in interleaved
# rounds; the script prints the median wall and CPU (user + sys) time, the real-time factor
# (simulated 10 s / median wall time) and the ratios, the prototype at its faster core (below).
# On a shared machine wall time includes waiting for a core, so the CPU columns are the steadier
# measure; the load average is printed with the figures.
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
bin=$(realpath "${1:-$src/build/src/hydtune}")
n=${2:-7}
scipy_n=${SCIPY_N:-$n}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# SciPy from the system packages (apt-get install -y python3-scipy python3-numpy) if the default
# python3 lacks it.
py=python3
if ! python3 -c 'import scipy' 2>/dev/null && [ -x /usr/bin/python3 ] &&
    /usr/bin/python3 -c 'import scipy' 2>/dev/null; then
  py=/usr/bin/python3
fi

paths=(
  "rk4_4|$bin simulate $src/tests/bench/pd_10s.json --out $tmp/rk4 --no-plots --no-report"
  "cvode|$bin simulate $src/tests/bench/pd_10s_cvode.json --out $tmp/cvode --no-plots --no-report"
)
if [ -f "$src/tests/bench/pd_10s_cvode_warm.json" ]; then
  paths+=("cvode_warm|$bin simulate $src/tests/bench/pd_10s_cvode_warm.json --out $tmp/cvode_warm --no-plots --no-report")
fi
if $py -c 'import scipy' 2>/dev/null; then
  # rtol 1e-6: about RK4/4's accuracy; 1e-8: CVODE's tolerance (scripts/scipy_prototype.py).
  for rtol in 1e-6 1e-8; do
    paths+=("scipy_$rtol|$py $src/scripts/scipy_prototype.py $src/tests/bench/pd_10s.json --rtol $rtol --out $tmp/scipy.csv")
  done
else
  echo "bench-simulate: SciPy not installed (apt-get install -y python3-scipy python3-numpy);" \
    "the prototype is skipped"
fi

printf '%s\n' "${paths[@]}" > "$tmp/paths"
python3 - "$n" "$scipy_n" "$tmp/paths" <<'EOF'
import os, resource, shlex, statistics, subprocess, sys, time

n, scipy_n = int(sys.argv[1]), int(sys.argv[2])
simulated = 10.0  # [s], tests/bench/pd_10s*.json
paths = [line.split("|", 1) for line in open(sys.argv[3]).read().splitlines()]
# The prototype is single-threaded and runs pinned to each core in turn: on this project's VMs
# the same prototype run has taken 1.0 s of integration on one vCPU and 1.3-1.8 s on the other,
# for minutes at a time (much of its swing was placement), so its ratios use its faster core.
# hydtune's paths run unpinned: they use both cores (the CSV is formatted on a second thread).
cores = sorted(os.sched_getaffinity(0))
runs = []  # (name, command, core or None)
for name, cmd in paths:
    if name.startswith("scipy") and len(cores) > 1:
        runs += [("%s@cpu%d" % (name, c), cmd, c) for c in cores]
    else:
        runs.append((name, cmd, None))
# Rounds: each round runs every path once (hydtune's paths n times, the prototype scipy_n), so a
# machine whose speed drifts over minutes (a shared VM) slows every path alike and the ratios
# compare runs made side by side.
walls = {name: [] for name, _, _ in runs}
cpus = {name: [] for name, _, _ in runs}
for r in range(max(n, scipy_n)):
    for name, cmd, core in runs:
        if r >= (scipy_n if name.startswith("scipy") else n):
            continue
        pin = (lambda c=core: os.sched_setaffinity(0, {c})) if core is not None else None
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(shlex.split(cmd), check=True, stdout=subprocess.DEVNULL, preexec_fn=pin)
        walls[name].append(time.perf_counter() - t0)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus[name].append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
results = {name: (statistics.median(walls[name]), statistics.median(cpus[name]), len(walls[name]))
           for name, _, _ in runs}

print("load average %s (cores: %d)" % (" ".join("%.2f" % x for x in os.getloadavg()),
                                      os.cpu_count()))
print("%-17s %4s %12s %12s %14s %16s" % ("path", "runs", "wall [ms]", "cpu [ms]",
                                         "real time x", "real time x cpu"))
for name, (w, c, k) in results.items():
    print("%-17s %4d %12.1f %12.1f %14.0f %16.0f" % (name, k, 1e3 * w, 1e3 * c, simulated / w,
                                                    simulated / c))
# Each prototype tolerance at its faster core (the smaller median wall time).
best = {}
for name, (w, c, _) in results.items():
    if name.startswith("scipy"):
        base = name.split("@")[0]
        if base not in best or w < best[base][0]:
            best[base] = (w, c, name)
for s, (sw, sc, at) in best.items():
    for name, (w, c, _) in results.items():
        if not name.startswith("scipy"):
            print("%-17s / %-10s  wall %5.0fx   cpu %5.0fx" % (at, name, sw / w, sc / c))
EOF
