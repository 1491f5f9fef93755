#!/usr/bin/env python3
"""SciPy prototype of `hydtune simulate` on one PD run: a benchmark aid, not part of hydtune.

The same work as the C++ fast path, written the way a sampled-data loop has to be written with
solve_ivp: at every controller sample the PD command is computed from the state, held, and the
plant is integrated over one sample period by a fresh solve_ivp call (the held command makes the
vector field discontinuous at each sample, so one long solve_ivp call would be wrong).

Plant: models/hydtune/plant.h eq. (6) with its regularisation (laminar zone of the signed root,
cavitation-limited bulk modulus, viscous + Coulomb/Stribeck friction), command saturation at the
spool limit, end stops not modelled (leaving the stroke is an error). Parameters are read from
the experiment's plant file (models/paper_rig.json); the PD gains, sine reference, duration and
sample rate from the experiment (default tests/bench/pd_10s.json). Writes a CSV with hydtune's
columns t,ref,x,v,pc,ps,xv,u,force,xv_dot.

  scripts/scipy_prototype.py [EXPERIMENT.json] [--out FILE.csv] [--method RK45] [--rtol 1e-6]
                             [--compare HYDTUNE_RUN.csv]

Accuracy on tests/bench/pd_10s.json, max |x - x_ref| against hydtune's CVODE at rtol 1e-11:
RK45 at rtol 1e-6 4.4e-8 m (hydtune RK4, 4 substeps: 6.7e-8 m), at rtol 1e-8 1.3e-8 m (hydtune
CVODE, rtol 1e-8: 3.2e-9 m). The absolute tolerances are hydtune's defaults.

Needs python3-scipy and python3-numpy (apt-get install -y python3-scipy python3-numpy); without
them it prints a message and exits 0, so scripts/bench-simulate.sh can skip it.
"""

import argparse
import json
import math
import os
import re
import sys
import time

try:
    import numpy as np
    from scipy.integrate import solve_ivp
except ImportError:
    print("scipy_prototype: SciPy/NumPy not installed (apt-get install -y python3-scipy "
          "python3-numpy); skipped")
    sys.exit(0)

# The units the plant and experiment files use (io/units.cpp has the full table).
UNITS = {
    "": 1.0, "m": 1.0, "mm": 1e-3, "um": 1e-6, "cm": 1e-2,
    "m^2": 1.0, "cm^2": 1e-4, "mm^2": 1e-6,
    "Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "bar": 1e5, "psi": 6894.757293168361,
    "s": 1.0, "ms": 1e-3, "Hz": 1.0, "kHz": 1e3, "rad/s": 1.0,
    "kg": 1.0,
}


def quantity(v):
    if isinstance(v, (int, float)):
        return float(v)
    m = re.fullmatch(r"\s*([-+0-9.eE]+)\s*(\S*)\s*", v)
    if not m or m.group(2) not in UNITS:
        raise ValueError("unsupported quantity %r" % v)
    return float(m.group(1)) * UNITS[m.group(2)]


def load_plant(path):
    j = json.load(open(path))
    q = lambda k, d=None: quantity(j.get(k, d))
    v, f, s = j.get("valve", {}), j.get("friction", {}), j.get("end_stops", {})
    if s.get("modelled", False):
        raise ValueError("the prototype does not model end stops")
    return dict(
        A=q("piston_area"), a=q("annulus_area"), L=q("retracted_length"), stroke=q("stroke"),
        V0=q("dead_volume", 0), ps=q("supply_pressure"), pt=q("tank_pressure", 0),
        beta=q("bulk_modulus"), c=q("flow_coefficient"), d=q("underlap"), cl=q("leakage", 0),
        m=q("mass"), g=q("gravity"), plam=q("laminar_pressure"), pcav=q("cavitation_pressure"),
        wcav=q("cavitation_width"),
        we=quantity(v.get("natural_frequency", 255.0)), ze=quantity(v.get("damping", 0.6)),
        ulim=quantity(v.get("spool_limit", 5e-3)),
        b=quantity(f.get("viscous", 0)), Fc=quantity(f.get("coulomb", 0)),
        Fs=quantity(f.get("stribeck", 0)), vs=quantity(f.get("stribeck_velocity", 0.01)),
        veps=quantity(f.get("smoothing_velocity", 1e-3)),
        cushion=quantity(s.get("cushion", 5e-3)),
    )


def make_rhs(p):
    A, a, L, V0, pt = p["A"], p["a"], p["L"], p["V0"], p["pt"]
    beta, c, d, cl, m, g = p["beta"], p["c"], p["d"], p["cl"], p["m"], p["g"]
    plam2, pcav, wcav = p["plam"] ** 2, p["pcav"], p["wcav"]
    we, ze, ulim = p["we"], p["ze"], p["ulim"]
    b, Fc, Fs, vs, veps = p["b"], p["Fc"], p["Fs"], p["vs"], p["veps"]
    sqrt, tanh, exp = math.sqrt, math.tanh, math.exp

    def root(dp):  # SignedRoot: dp (dp^2 + p_lam^2)^(-1/4)
        return dp / sqrt(sqrt(dp * dp + plam2))

    def rhs(t, y, u, ps):
        x, v, pc, xv, xvd = y
        fric = b * v
        if Fc != 0.0 or Fs != 0.0:
            r = v / vs
            fric += (Fc + Fs * exp(-r * r)) * tanh(v / veps)
        acc = (pc * A - ps * a - fric + m * g) / m
        z = (pc - pcav) / wcav
        beff = beta if z > 20.0 else beta * (0.5 + 0.5 * tanh(z))
        q = c * max(xv + d, 0.0) * root(ps - pc) - c * max(d - xv, 0.0) * root(pc - pt)
        dpc = beff / (V0 + A * (x - L)) * (q + cl * (ps - pc) - A * v)
        us = min(max(u, -ulim), ulim)
        dxvd = we * we * (us - xv) - 2.0 * ze * we * xvd
        return [v, acc, dpc, xvd, dxvd]

    return rhs


def equilibrium(p, x):
    ps, A, a = p["ps"], p["A"], p["a"]
    pc = (ps * a - p["m"] * p["g"]) / A  # StaticPressure
    # NullSpool = SpoolForFlow(q = -c_l (p_s - p_c)) with the regularised roots, as plant.h.
    root = lambda dp: dp / math.sqrt(math.sqrt(dp * dp + p["plam"] ** 2))
    rs, rc = root(ps - pc), root(pc - p["pt"])
    q = -p["cl"] * (ps - pc)
    c, d = p["c"], p["d"]
    if q >= 2 * c * d * rs:
        xv = q / (c * rs) - d
    elif q <= -2 * c * d * rc:
        xv = q / (c * rc) + d
    else:
        xv = (q / c - d * (rs - rc)) / (rs + rc)
    return [x, 0.0, pc, xv, 0.0]


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("experiment", nargs="?",
                    default=os.path.join(here, "..", "tests", "bench", "pd_10s.json"))
    ap.add_argument("--out", default="scipy_pd.csv")
    ap.add_argument("--method", default="RK45", help="solve_ivp method (RK45, DOP853, LSODA, BDF)")
    ap.add_argument("--rtol", type=float, default=1e-6,
                    help="1e-6 (default): about the accuracy of hydtune's RK4 with 4 substeps; "
                         "1e-8: hydtune's CVODE tolerance")
    ap.add_argument("--compare", help="a hydtune run CSV: print max |x - x_hydtune|")
    args = ap.parse_args()

    e = json.load(open(args.experiment))
    p = load_plant(os.path.join(os.path.dirname(args.experiment), e["plant"]))
    run = e["runs"][0]
    ctl = run["controller"]
    if ctl.get("type") != "pd":
        raise SystemExit("scipy_prototype: the first run must be a PD controller")
    kp, kd = float(ctl["kp"]), float(ctl["kd"])
    ref = e["reference"]
    if ref.get("type") != "sine":
        raise SystemExit("scipy_prototype: the reference must be a sine")
    amp, freq = quantity(ref["amplitude"]), quantity(ref["frequency"])
    off, ph = quantity(ref.get("offset", 0)), math.radians(float(ref.get("phase_deg", 0)))
    duration, rate = quantity(e["duration"]), quantity(e["sample_rate"])
    n, dt = round(duration * rate), 1.0 / rate
    # hydtune's default tolerances (core/integrators.h): x, v, p_c, x_v, x_v'.
    atol = np.array([1e-10, 1e-8, 1e-1, 1e-10, 1e-8])

    rhs = make_rhs(p)
    L, ps, w = p["L"], p["ps"], 2.0 * math.pi * freq
    y = equilibrium(p, L + off + amp * math.sin(ph))
    rows = []
    t0 = time.perf_counter()
    for i in range(n):
        t = i * dt
        r, rd = L + off + amp * math.sin(w * t + ph), amp * w * math.cos(w * t + ph)
        u = kp * (r - y[0]) + kd * (rd - y[1])
        u = min(max(u, -p["ulim"]), p["ulim"])
        rows.append((t, r, y[0], y[1], y[2], ps, y[3], u, y[2] * p["A"] - ps * p["a"], y[4]))
        sol = solve_ivp(rhs, (t, (i + 1) * dt), y, method=args.method, args=(u, ps),
                        rtol=args.rtol, atol=atol)
        if not sol.success:
            raise SystemExit("scipy_prototype: solve_ivp failed at t = %g s: %s" % (t, sol.message))
        y = sol.y[:, -1].tolist()
        ext = y[0] - L
        if not (p["cushion"] <= ext <= p["stroke"]):
            raise SystemExit("scipy_prototype: end stop reached at t = %g s" % t)
    sim_s = time.perf_counter() - t0
    with open(args.out, "w") as f:
        f.write("t,ref,x,v,pc,ps,xv,u,force,xv_dot\n")
        for row in rows:
            f.write(",".join(repr(v) for v in row) + "\n")
    msg = "scipy_prototype: %d samples, %s rtol %g, integration loop %.2f s" % (
        n, args.method, args.rtol, sim_s)
    if args.compare:
        import csv
        with open(args.compare) as f:
            xs = [float(r["x"]) for r in csv.DictReader(f)]
        dev = max(abs(a[2] - b) for a, b in zip(rows, xs))
        msg += ", max |x - x_hydtune| %.3g m" % dev
    print(msg)


if __name__ == "__main__":
    main()
