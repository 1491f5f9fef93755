"""hydtune.analyze against `hydtune analyze` (CTest with /usr/bin/python3):
  analyze_test.py HYDTUNE CONTROLLER.json
The returned dict is analysis.json value for value (its frequency responses numpy arrays), and
its "statespace" each point's .mat.json; a bad use raises ValueError naming the key."""
import os
import sys
import tempfile

import numpy as np

import hydtune
import same

cli, controller = sys.argv[1:3]
checks = []
with tempfile.TemporaryDirectory() as tmp:
    same.run_cli(cli, "analyze", controller, "--out", tmp, "--no-plots", "--no-report",
                 "--frequencies", "5")
    want = same.load(os.path.join(tmp, "analysis.json"))
    got = hydtune.analyze(controller, frequencies=[5.0])
    statespace = got.pop("statespace")
    diffs = same.differences(got, want)
    mats = sorted(f for f in os.listdir(tmp) if f.endswith(".mat.json"))
    if sorted(k + ".mat.json" for k in statespace) != mats:
        checks.append(f"statespace {sorted(statespace)} vs files {mats}")
    for k, ss in statespace.items():
        diffs += same.differences(ss, same.load(os.path.join(tmp, k + ".mat.json")), k)
point = got["points"][0]
cl = point["closed_loop"]
if not (isinstance(cl["frequency_hz"], np.ndarray) and cl["frequency_hz"].ndim == 1 and
        np.any(np.isclose(cl["frequency_hz"], 5.0))):
    checks.append("closed_loop.frequency_hz: a numpy array holding the extra 5 Hz")
ss = next(iter(statespace.values()))
if not (isinstance(ss["A"], np.ndarray) and ss["A"].ndim == 2 and
        ss["A"].shape[0] == ss["A"].shape[1] == ss["B"].shape[0]):
    checks.append("statespace A, B: square and matching 2-D numpy arrays")
try:
    hydtune.analyze(controller, use="baseline")
    checks.append("use='baseline' on a file without one raised nothing")
except ValueError as e:
    if "baseline" not in str(e) or controller not in str(e):
        checks.append(f"the error names the file and key: {e}")
sys.exit(same.report("python analyze", diffs, checks))
