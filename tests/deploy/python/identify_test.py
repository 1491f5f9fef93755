"""hydtune.identify against `hydtune identify` (CTest with /usr/bin/python3):
  identify_test.py HYDTUNE EXPERIMENTS/examples/identify
A 3 s rig log simulated from rig_log.json (through hydtune.simulate), fitted from guess.json: the
returned dict is the identified plant file the CLI writes, value for value (its correlation a
2-D numpy array), and out= writes the same bytes; an unknown free key raises ValueError."""
import json
import os
import sys
import tempfile

import numpy as np

import hydtune
import same

cli, folder = sys.argv[1:3]
checks = []
with tempfile.TemporaryDirectory() as tmp:
    exp = same.load(os.path.join(folder, "rig_log.json"))
    exp["duration"] = "3 s"
    exp["plant"] = os.path.join(folder, exp["plant"])
    exp_path = os.path.join(tmp, "rig_log.json")
    with open(exp_path, "w") as f:
        json.dump(exp, f)
    runs = hydtune.simulate(exp_path, out=os.path.join(tmp, "run"))
    logs = sorted(os.path.join(tmp, "run", f) for f in os.listdir(os.path.join(tmp, "run"))
                  if f.endswith("_measured.csv"))
    guess = os.path.join(folder, "guess.json")
    cli_out = os.path.join(tmp, "cli_identified.json")
    same.run_cli(cli, "identify", "--model", guess, "--log", *logs, "--out", cli_out,
                 "--no-plots", "--no-report", "--name", "py_test")
    want = same.load(cli_out)
    py_out = os.path.join(tmp, "py_identified.json")
    got = hydtune.identify(guess, logs, name="py_test", out=py_out)
    diffs = same.differences(got, want)
    with open(cli_out, "rb") as a, open(py_out, "rb") as b:
        if a.read() != b.read():
            checks.append("out=: the bytes of the CLI's identified plant")
    corr = got["identification"]["correlation"]["matrix"]
    if not (isinstance(corr, np.ndarray) and corr.ndim == 2 and corr.shape[0] == corr.shape[1]):
        checks.append("identification.correlation.matrix: a square 2-D numpy array")
    try:
        hydtune.identify(guess, logs, free=["bulk_modulos"])
        checks.append("free=['bulk_modulos'] raised nothing")
    except ValueError as e:
        if "bulk_modulus" not in str(e):
            checks.append(f"the error suggests the key: {e}")
sys.exit(same.report("python identify", diffs, checks))
