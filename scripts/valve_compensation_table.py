#!/usr/bin/env python3
"""Deadband and backlash compensation against the valve's, on both controllers of a controller file.

Usage: scripts/valve_compensation_table.py HYDTUNE CONTROLLER.json OUT_DIR

The experiment of scripts/rig_effects_table.py (the paper rig, 0.5 ms valve delay, rig sensors,
a hold at mid-stroke from 1 mm off and the 6 Hz, 10 mm sine, 2 s) with a valve deadband and
a "deadband_compensation" and "backlash_compensation" beside the file's reference (both
controllers alike). Prints the Markdown table of docs/rig-effects.md#valve-compensation.
"""
import importlib.util
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("rig", os.path.join(HERE, "rig_effects_table.py"))
rig = importlib.util.module_from_spec(spec)
spec.loader.exec_module(rig)

DB = {"valve.deadband_positive": 20e-6, "valve.deadband_negative": 10e-6}
BL = {"valve.backlash": 25e-6}
EXACT_DB, EXACT_BL = ("20 um", "10 um", None), (None, None, "25 um")
CASES = [("deadband +20/-10 um, none", DB, None),
         ("deadband +20/-10 um, +20/-10 um (exact)", DB, EXACT_DB),
         ("deadband +20/-10 um, +10/-5 um (half)", DB, ("10 um", "5 um", None)),
         ("deadband +20/-10 um, +30/-15 um (1.5x)", DB, ("30 um", "15 um", None)),
         ("no deadband, +20/-10 um", {}, EXACT_DB),
         ("no deadband, +4/-2 um", {}, ("4 um", "2 um", None)),
         ("backlash 25 um, none", BL, None),
         ("backlash 25 um, 25 um (exact)", BL, EXACT_BL),
         ("backlash 25 um, 12.5 um (half)", BL, (None, None, "12.5 um")),
         ("backlash 25 um, 37.5 um (1.5x)", BL, (None, None, "37.5 um")),
         ("no backlash, 25 um", {}, EXACT_BL),
         ("every rig effect (jitter 50 us), none", "all", None),
         ("every rig effect (jitter 50 us), deadband +20/-10 um", "all", EXACT_DB),
         ("every rig effect (jitter 50 us), deadband and backlash exact", "all",
          ("20 um", "10 um", "25 um"))]


def compensation(comp):
    c = {}
    if comp[0]:
        c["deadband_compensation"] = {"positive": comp[0], "negative": comp[1]}
    if comp[2]:
        c["backlash_compensation"] = comp[2]
    return c


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    hydtune, controller, out = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3]
    os.makedirs(out, exist_ok=True)
    print("| valve effect, compensation | sine RMS: backstepping / baseline [mm] | "
          "hold offset [um] | hold half p-p [um] |")
    print("|---|---|---|---|")
    for i, (name, fields, comp) in enumerate(CASES):
        f, b, r = (rig.ALL[1], rig.ALL[2], rig.ALL[3]) if fields == "all" else (fields, {}, {})
        e = rig.experiment(f"dbc{i}", f, b, r, controller, 2.0)
        if comp:
            for run in e["runs"]:
                run["controller"].update(compensation(comp))
        path = os.path.join(out, f"dbc{i}.json")
        json.dump(e, open(path, "w"), indent=1)
        s = rig.simulate_stats(hydtune, path, os.path.join(out, f"dbc{i}"), name)
        if s is None:
            continue
        print(f"| {name} | {s['controller_sine'][0]*1e3:.4f} / {s['baseline_sine'][0]*1e3:.4f} | "
              f"{s['controller_hold'][1]*1e6:.2f} / {s['baseline_hold'][1]*1e6:.2f} | "
              f"{s['controller_hold'][2]*1e6:.2f} / {s['baseline_hold'][2]*1e6:.2f} |")


if __name__ == "__main__":
    main()
