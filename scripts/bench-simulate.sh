#!/usr/bin/env bash
# Whole-process timing of `hydtune simulate` on the 10 s PD benchmark (tests/bench/pd_10s*.json:
# start, read, simulate, write the run CSV and metrics.json, no plots), against the SciPy
# prototype of the same work (scripts/scipy_prototype.py).
#   scripts/bench-simulate.sh [HYDTUNE_BINARY] [N]      (defaults: build/src/hydtune, 7)
# Each path runs N times (the prototype SCIPY_N times, default N), in interleaved rounds; the
# script prints the median wall and CPU (user + sys) time, the real-time factor (simulated 10 s /
# median wall time) and the ratios. On a shared machine wall time includes waiting for a core, so the CPU columns are the
# steadier measure; the load average is printed with the figures.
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
  "rk4_4|$bin simulate $src/tests/bench/pd_10s.json --out $tmp/rk4 --no-plots"
  "cvode|$bin simulate $src/tests/bench/pd_10s_cvode.json --out $tmp/cvode --no-plots"
)
if [ -f "$src/tests/bench/pd_10s_cvode_warm.json" ]; then
  paths+=("cvode_warm|$bin simulate $src/tests/bench/pd_10s_cvode_warm.json --out $tmp/cvode_warm --no-plots")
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
# Rounds: each round runs every path once (hydtune's paths n times, the prototype scipy_n), so a
# machine whose speed drifts over minutes (a shared VM) slows every path alike and the ratios
# compare runs made side by side.
walls = {name: [] for name, _ in paths}
cpus = {name: [] for name, _ in paths}
for r in range(max(n, scipy_n)):
    for name, cmd in paths:
        if r >= (scipy_n if name.startswith("scipy") else n):
            continue
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(shlex.split(cmd), check=True, stdout=subprocess.DEVNULL)
        walls[name].append(time.perf_counter() - t0)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus[name].append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
results = {name: (statistics.median(walls[name]), statistics.median(cpus[name]), len(walls[name]))
           for name, _ in paths}

print("load average %s (cores: %d)" % (" ".join("%.2f" % x for x in os.getloadavg()),
                                      os.cpu_count()))
print("%-11s %4s %12s %12s %14s %16s" % ("path", "runs", "wall [ms]", "cpu [ms]",
                                         "real time x", "real time x cpu"))
for name, (w, c, k) in results.items():
    print("%-11s %4d %12.1f %12.1f %14.0f %16.0f" % (name, k, 1e3 * w, 1e3 * c, simulated / w,
                                                    simulated / c))
for s in [k for k in results if k.startswith("scipy")]:
    sw, sc, _ = results[s]
    for name, (w, c, _) in results.items():
        if not name.startswith("scipy"):
            print("%-11s / %-10s  wall %5.0fx   cpu %5.0fx" % (s, name, sw / w, sc / c))
EOF
