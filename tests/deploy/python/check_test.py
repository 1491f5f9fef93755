"""hydtune.check against `hydtune check` (CTest with /usr/bin/python3):
  check_test.py HYDTUNE CONTROLLER.json
The returned dict is CHECK.json value for value, the nominal check and a 3-plant Monte Carlo
run; negative samples raise ValueError."""
import os
import sys
import tempfile

import hydtune
import same

cli, controller = sys.argv[1:3]
checks = []
with tempfile.TemporaryDirectory() as tmp:
    out = os.path.join(tmp, "check.json")
    same.run_cli(cli, "check", controller, "--samples", "3", "--seed", "7", "--threads", "2",
                 "--quiet", "--out", out)
    want = same.load(out)
got = hydtune.check(controller, samples=3, seed=7, threads=2)
diffs = same.differences(got, want)
if got.get("samples", {}).get("count") != 3:
    checks.append("samples.count: 3 drawn plants")
if not isinstance(got.get("pass"), bool):
    checks.append("pass: a bool")
try:
    hydtune.check(controller, samples=-1)
    checks.append("samples=-1 raised nothing")
except ValueError as e:
    if "samples" not in str(e):
        checks.append(f"the error names samples: {e}")
sys.exit(same.report("python check", diffs, checks))
