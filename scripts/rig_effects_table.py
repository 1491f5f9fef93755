#!/usr/bin/env python3
"""Each rig effect alone and all together, on both controllers of a controller file.

Usage: scripts/rig_effects_table.py HYDTUNE CONTROLLER.json OUT_DIR [--duration S]

For each effect, writes OUT_DIR/<effect>.json: the paper rig (models/paper_rig.json) with the
0.5 ms valve delay, rig sensors (x 1 um, p_c and p_s 10 kPa, x_v 0.1 um; no velocity channels)
and the effect, running the file's backstepping ("controller") and its baseline on a hold at
mid-stroke (from 1 um off... 1 mm off) and on the 6 Hz, 10 mm sine. Runs `hydtune simulate` and
prints a Markdown table: the sine's RMS error, the hold's mean offset and half peak-to-peak over
the last half, and the saturated fraction. The numbers of docs/rig-effects.md come from here.
"""
import copy
import csv
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RIPPLE = {"type": "sine", "amplitude": "5 bar", "frequency": "12 Hz", "offset": "1500 psi"}
# name: (plant fields, sensor biases, run settings)
EFFECTS = [
    ("none", {}, {}, {}),
    ("p_c bias +1 bar", {}, {"pc": "1 bar"}, {}),
    ("p_s bias -1 bar", {}, {"ps": "-1 bar"}, {}),
    ("null offset +10 um", {"valve.null_offset": 10e-6}, {}, {}),
    ("leakage 1e-12", {"leakage": 1e-12}, {}, {}),
    ("deadband +20/-10 um", {"valve.deadband_positive": 20e-6, "valve.deadband_negative": 10e-6},
     {}, {}),
    ("backlash 25 um", {"valve.backlash": 25e-6}, {}, {}),
    ("ripple 12 Hz +-5 bar", {}, {}, {"supply": RIPPLE}),
    ("sag 10 bar at the sine's peak flow", {"supply_droop": 2.3e9, "supply_time_constant": 0.02}, {}, {}),
    ("air 1 %", {"air_fraction": 0.01}, {}, {}),
    ("jitter +-50 us", {}, {}, {"jitter": {"amplitude": "50 us"}}),
    ("jitter +-200 us", {}, {}, {"jitter": {"amplitude": "200 us"}}),
    ("jitter +-50 us, measured timestamps", {}, {},
     {"jitter": {"amplitude": "50 us", "timestamps": "measured"}}),
    ("jitter +-200 us, measured timestamps", {}, {},
     {"jitter": {"amplitude": "200 us", "timestamps": "measured"}}),
    ("valve 20 % slower", {"valve.natural_frequency": "204 rad/s"}, {}, {}),
    ("valve delay 0 (not 0.5 ms)", {"valve.delay": "0 ms"}, {}, {}),
    ("valve delay 0.7 ms (not 0.5 ms)", {"valve.delay": "0.7 ms"}, {}, {}),
]
ALL = ("all of them (jitter 50 us)", {}, {}, {})
for _, f, b, r in EFFECTS[1:11]:
    ALL[1].update(f)
    ALL[2].update(b)
    ALL[3].update(r)
EFFECTS.append(ALL)


def set_field(plant, dotted, value):
    obj = plant
    keys = dotted.split(".")
    for k in keys[:-1]:
        obj = obj.setdefault(k, {})
    obj[keys[-1]] = value


def experiment(name, fields, biases, settings, controller, duration):
    plant = json.load(open(os.path.join(ROOT, "models", "paper_rig.json")))
    plant["valve"]["delay"] = "0.5 ms"
    for k, v in fields.items():
        set_field(plant, k, v)
    sensors = {"x": {"noise": "1 um"}, "pc": {"noise": "10 kPa"}, "ps": {"noise": "10 kPa"},
               "xv": {"noise": "0.1 um"}, "v": {"source": "none"}, "xv_dot": {"source": "none"}}
    for ch, b in biases.items():
        sensors[ch]["bias"] = b
    hold = {"type": "constant", "value": "0.15 m"}
    sine = {"type": "sine", "amplitude": "10 mm", "frequency": "6 Hz", "offset": "0.15 m"}
    runs = []
    for use in ("controller", "baseline"):
        c = {"file": controller, "use": use}
        runs.append({"name": use + "_hold", "controller": c, "reference": hold,
                     "initial": {"extension": "0.151 m"}})
        runs.append({"name": use + "_sine", "controller": c, "reference": sine})
    e = {"schema": "hydtune.experiment/1", "name": name, "plant": plant,
         "duration": f"{duration} s", "seed": 1, "integrator": {"type": "rk", "substeps": 10},
         "sensors": sensors, "runs": runs}
    e.update(copy.deepcopy(settings))
    return e


def stats(path, col_ref="ref"):
    rows = list(csv.DictReader(open(path)))
    half = rows[len(rows) // 2:]
    e = [float(r["x"]) - float(r[col_ref]) for r in half]
    x = [float(r["x"]) for r in half]
    u = [float(r["u"]) for r in rows]
    sat = sum(1 for v in u if abs(v) >= 5e-3 * (1 - 1e-12)) / len(u)
    rms = (sum(v * v for v in e) / len(e)) ** 0.5
    return rms, sum(e) / len(e), 0.5 * (max(x) - min(x)), sat


def simulate_stats(hydtune, path, out_dir, name):
    """Runs the experiment at `path`; the stats of its four runs, or None (a table row says why)."""
    res = subprocess.run([hydtune, "simulate", path, "--no-plots", "--no-report", "--out", out_dir],
                         capture_output=True, text=True)
    if res.returncode != 0:
        print(f"| {name} | simulate exit {res.returncode}: {res.stderr.strip()[:120]} |")
        return None
    return {k: stats(os.path.join(out_dir, k + ".csv")) for k in
            ("controller_sine", "baseline_sine", "controller_hold", "baseline_hold")}


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    hydtune, controller, out = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3]
    duration = float(sys.argv[5]) if len(sys.argv) > 5 and sys.argv[4] == "--duration" else 2.0
    os.makedirs(out, exist_ok=True)
    print("| effect | sine RMS: backstepping / baseline [mm] | hold offset [um] | "
          "hold half p-p [um] | saturated [%] |")
    print("|---|---|---|---|---|")
    for i, (name, f, b, r) in enumerate(EFFECTS):
        path = os.path.join(out, f"effect{i:02d}.json")
        json.dump(experiment(f"effect{i:02d}", f, b, r, controller, duration), open(path, "w"),
                  indent=1)
        s = simulate_stats(hydtune, path, os.path.join(out, f"effect{i:02d}"), name)
        if s is None:
            continue
        sat = max(s["controller_sine"][3], s["controller_hold"][3]) * 100
        satb = max(s["baseline_sine"][3], s["baseline_hold"][3]) * 100
        print(f"| {name} | {s['controller_sine'][0]*1e3:.4f} / {s['baseline_sine'][0]*1e3:.4f} | "
              f"{s['controller_hold'][1]*1e6:.2f} / {s['baseline_hold'][1]*1e6:.2f} | "
              f"{s['controller_hold'][2]*1e6:.2f} / {s['baseline_hold'][2]*1e6:.2f} | "
              f"{sat:.1f} / {satb:.1f} |")


if __name__ == "__main__":
    main()
