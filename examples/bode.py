#!/usr/bin/env python3
"""A Bode plot of a tuned controller file: the loop gain at the valve command and the closed-loop
response x / x^d at each rest point, with matplotlib.

    python3 examples/bode.py CONTROLLER.json [--hydtune PATH/hydtune] [--out bode.png]

The Python package does not bind `analyze` yet, so this runs `hydtune analyze` (the one-sample
closed loop the stability check linearises: plant, valve delay, observer and law) and plots its
DIR/analysis.json ("hydtune.analysis/1"). The package's simulate() gives time responses.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def analyze(hydtune, controller):
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([hydtune, "analyze", controller, "--out", out, "--no-plots",
                        "--no-report"], check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(out, "analysis.json")) as f:
            return json.load(f)


def plot(analysis, path):
    fig, (mag, ph) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for p in analysis["points"]:
        for key, style, what in (("loop_response", "--", "loop"), ("closed_loop", "-", "x/x^d")):
            f = [r["frequency_hz"] for r in p[key]]
            mag.semilogx(f, [r["magnitude_db"] for r in p[key]], style,
                         label=f"{what}, {p['label']}")
            ph.semilogx(f, [r["phase_deg"] for r in p[key]], style)
    mag.axhline(0.0, color="grey", lw=0.5)
    mag.set_ylabel("magnitude [dB]")
    ph.set_ylabel("phase [deg]")
    ph.set_xlabel("frequency [Hz]")
    mag.legend(fontsize=7)
    mag.set_title(f"{analysis['controller']} at {analysis['sample_rate_hz']:g} Hz")
    for a in (mag, ph):
        a.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("controller")
    ap.add_argument("--hydtune", default=shutil.which("hydtune") or "hydtune")
    ap.add_argument("--out", default="bode.png")
    a = ap.parse_args()
    result = analyze(a.hydtune, a.controller)
    plot(result, a.out)
    n = len(result["points"])
    print(f"bode: {n} rest points of {a.controller} plotted to {a.out}")


if __name__ == "__main__":
    sys.exit(main())
