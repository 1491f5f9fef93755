"""hydtune.optimize against `hydtune optimize` (CTest with /usr/bin/python3):
  optimize_test.py HYDTUNE PLANT.json
On a small tune (the paper's plant, a 12-evaluation budget, two short scenarios) the returned
dict is the controller file the CLI writes, value for value, and out= writes the same bytes; a
bad tune raises ValueError naming the file and key."""
import json
import os
import sys
import tempfile

import hydtune
import same

cli, plant = sys.argv[1:3]
checks = []
tune = {
    "schema": "hydtune.tune/1", "name": "python_small", "plant": plant,
    "defaults": {"duration": "0.4 s", "integrator": {"type": "rk", "substeps": 4}},
    "controller": {"type": "backstepping", "k1": 4e5, "k2": 1e4, "k3": 100, "k4": 200,
                   "k5": 200, "gamma4": 3e10, "gamma5": 3e7,
                   "free": {"k3": [1, 1e4], "gamma4": [1e5, 1e13]}},
    "scenarios": [
        {"name": "sine", "reference": {"type": "sine", "amplitude": "5 mm",
                                       "frequency": "4 Hz", "offset": "0.15 m"}},
        {"name": "hold", "initial": {"extension": "0.151 m"},
         "reference": {"type": "constant", "value": "0.15 m"}}],
    "stability": {"criterion": "damping", "extensions": ["0.15 m"]},
    "algorithm": {"global": "GN_ISRES", "global_maxeval": 6, "local": "LN_COBYLA",
                  "local_maxeval": 6},
}
with tempfile.TemporaryDirectory() as tmp:
    path = os.path.join(tmp, "tune.json")
    with open(path, "w") as f:
        json.dump(tune, f)
    cli_out = os.path.join(tmp, "cli.controller.json")
    same.run_cli(cli, "optimize", path, "--out", cli_out, "--threads", "2", "--quiet",
                 "--no-report")
    want = same.load(cli_out)
    py_out = os.path.join(tmp, "py", "python.controller.json")
    got = hydtune.optimize(path, threads=2, out=py_out)
    diffs = same.differences(got, want)
    with open(cli_out, "rb") as a, open(py_out, "rb") as b:
        if a.read() != b.read():
            checks.append("out=: the bytes of the CLI's controller file")
    if got["feasible"] is not True or "k3" not in got["controller"]:
        checks.append("a feasible backstepping block with its gains")
    tune["controller"]["free"]["k3"] = [10, 1]
    with open(path, "w") as f:
        json.dump(tune, f)
    try:
        hydtune.optimize(path)
        checks.append("bounds [10, 1] raised nothing")
    except ValueError as e:
        if path not in str(e) or "k3" not in str(e):
            checks.append(f"the error names the file and key: {e}")
sys.exit(same.report("python optimize", diffs, checks))
