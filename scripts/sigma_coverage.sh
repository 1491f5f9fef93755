#!/usr/bin/env bash
# Coverage of identify's reported sigma : over N noise seeds, how often the
# true value lies within 2 sigma, the mean z and the largest |z|, per parameter, with a right
# model. The plants, the guess and the experiments are those of
# tests/cases/identify_sigma_coverage.json (the CTest case checks 20 seeds); the logs come from
# simulate with CVODE (rtol 1e-9), not from identify's fixed-step RK4 path.
#
#   scripts/sigma_coverage.sh [BINARY] [SEEDS] [WORKDIR]
#     BINARY   default build/src/hydtune
#     SEEDS    default 20; seeds 301.. (default free set) and 401.. (mass and valve pair free)
#     WORKDIR  default a new temporary folder
#
# Besides each count, the table shows what the count would be without the small-sample t factor
# (z times t_{C-1,0.975}/z_{0.975}, C the fit's sigma_clusters), i.e. with the plain CR1
# sandwich. Needs python3 (standard library only). Exit 0 whatever the counts: it reports.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="$(realpath "${1:-$here/build/src/hydtune}")"
seeds="${2:-20}"
work="${3:-$(mktemp -d)}"
mkdir -p "$work"
case_file="$here/tests/cases/identify_sigma_coverage.json"
free_all="bulk_modulus,flow_coefficient,friction.viscous,friction.coulomb,mass,valve.natural_frequency,valve.damping"

python3 - "$case_file" "$work" "$seeds" <<'EOF'
import json, sys
case, work, n = json.load(open(sys.argv[1])), sys.argv[2], int(sys.argv[3])
for name, content in case["files"].items():
    if name.startswith("exp"):
        base = 300 if name == "exp.json" else 400
        run = content["runs"][0]
        content["runs"] = [dict(run, name="s%02d" % k, seed=base + k) for k in range(1, n + 1)]
    json.dump(content, open(f"{work}/{name}", "w"), indent=2)
EOF

start=$(date +%s.%N)
log="$work/runs.log"  # the commands' output and progress
: >"$log"
"$bin" simulate "$work/exp.json" --out "$work/a" --no-plots --no-report >>"$log" 2>&1
"$bin" simulate "$work/exp_mass_valve.json" --out "$work/b" --no-plots --no-report >>"$log" 2>&1
for k in $(seq -f %02g 1 "$seeds"); do
  "$bin" identify --model "$work/guess.json" --log "$work/a/s${k}_measured.csv" \
    --out "$work/a$k.json" --no-plots --no-report >>"$log" 2>&1
  "$bin" identify --model "$work/guess.json" --log "$work/b/s${k}_measured.csv" --free "$free_all" \
    --out "$work/b$k.json" --no-plots --no-report >>"$log" 2>&1
done
end=$(date +%s.%N)

python3 - "$work" "$seeds" "$start" "$end" <<'EOF'
import json, math, sys
work, n = sys.argv[1], int(sys.argv[2])
def t975(df):  # Student's t quantile by bisection on the CDF (regularized incomplete beta)
    def ibeta(x, a, b):
        if x > (a + 1) / (a + b + 2): return 1 - ibeta(1 - x, b, a)
        front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)) / a
        f, c, d = 1.0, 1.0, 0.0
        for i in range(400):
            m = i // 2
            num = 1.0 if i == 0 else (m * (b - m) * x / ((a + 2*m - 1) * (a + 2*m)) if i % 2 == 0 else -((a + m) * (a + b + m) * x) / ((a + 2*m) * (a + 2*m + 1)))
            d = 1 / (1 + num * d or 1e-300); c = 1 + num / c or 1e-300; f *= c * d
            if abs(1 - c * d) < 1e-15: break
        return front * (f - 1)
    lo, hi = 0.0, 100.0
    for _ in range(200):
        mid = (lo + hi) / 2
        (lo, hi) = (mid, hi) if 1 - 0.5 * ibeta(df / (df + mid * mid), df / 2, 0.5) < 0.975 else (lo, mid)
    return (lo + hi) / 2
sets = [("a", "default free set", {"bulk_modulus": 1e9, "flow_coefficient": 1.2e-4, "friction.viscous": 600.0, "friction.coulomb": 40.0}),
        ("b", "mass and the valve pair free too", {"bulk_modulus": 1e9, "flow_coefficient": 1.2e-4, "friction.viscous": 600.0,
                                                   "friction.coulomb": 40.0, "mass": 33.0, "valve.natural_frequency": 300.0, "valve.damping": 0.7})]
print(f"sigma coverage over {n} seeds (CVODE logs), {float(sys.argv[4]) - float(sys.argv[3]):.0f} s wall")
for prefix, title, truth in sets:
    ids = [json.load(open(f"{work}/{prefix}{k:02d}.json"))["identification"] for k in range(1, n + 1)]
    print(f"\n{title}:")
    print(f"{'parameter':26} {'within 2 sigma':>14} {'mean z':>8} {'max |z|':>8} {'mean error':>11}   without the t factor: within 2, max |z|")
    for p, t in truth.items():
        z = [(i["parameters"][p]["value"] - t) / i["parameters"][p]["std"] for i in ids]
        f = [t975(i["sigma_clusters"] - 1) / 1.959963984540054 for i in ids]
        z1 = [a * b for a, b in zip(z, f)]
        err = sum(i["parameters"][p]["value"] / t - 1 for i in ids) / n * 100
        print(f"{p:26} {sum(abs(x) <= 2 for x in z):>9d} / {n:<2d} {sum(z) / n:>+8.2f} {max(map(abs, z)):>8.2f} {err:>+10.4f}%"
              f"   {sum(abs(x) <= 2 for x in z1):>3d} / {n}, {max(map(abs, z1)):.2f}")
EOF
