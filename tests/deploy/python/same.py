"""What the Python package's analyze, check, optimize and identify tests share: the CLI run
into a temporary folder, and a comparison of a returned dict with the JSON file the CLI wrote
(lists of numbers come back as numpy arrays, null as NaN, and lists of number records as
dicts of such columns)."""
import json
import math
import subprocess

import numpy as np


def run_cli(cli, *args):
    subprocess.run([cli, *args], check=True, stdout=subprocess.DEVNULL)


def load(path):
    with open(path) as f:
        return json.load(f)


def _number(v):
    return v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))


def _records(v):
    return isinstance(v, list) and v and isinstance(v[0], dict) and v[0] and all(
        isinstance(r, dict) and set(r) == set(v[0]) and all(map(_number, r.values())) for r in v)


def differences(got, want, path="", out=None):
    """Where `got` (the Python result) and `want` (the CLI's JSON) differ, value for value; a
    list of number records in `want` is a dict of columns in `got`."""
    out = [] if out is None else out
    if _records(want):
        want = {k: [r[k] for r in want] for k in want[0]}
    if isinstance(want, dict):
        if not isinstance(got, dict) or set(got) != set(want):
            out.append(f"{path}: keys {sorted(got) if isinstance(got, dict) else type(got)} "
                       f"!= {sorted(want)}")
            return out
        for k in want:
            differences(got[k], want[k], f"{path}.{k}", out)
    elif isinstance(want, list) and want and all(_number(v) or isinstance(v, list) for v in want):
        w = np.array([[math.nan if x is None else x for x in v] if isinstance(v, list)
                      else (math.nan if v is None else v) for v in want], dtype=float)
        if not isinstance(got, np.ndarray) or got.shape != w.shape or \
                not np.array_equal(got, w, equal_nan=True):
            out.append(f"{path}: {got!r:.80} != {want!r:.80}")
    elif isinstance(want, list):
        if not isinstance(got, list) or len(got) != len(want):
            out.append(f"{path}: {len(got) if isinstance(got, list) else type(got)} items "
                       f"!= {len(want)}")
            return out
        for i, (g, w) in enumerate(zip(got, want)):
            differences(g, w, f"{path}[{i}]", out)
    elif got != want:
        out.append(f"{path}: {got!r} != {want!r}")
    return out


def report(name, diffs, checks):
    """Prints the differences and failed checks; the exit status for CTest."""
    for d in diffs[:20]:
        print("DIFF:", d)
    for c in checks:
        print("FAIL:", c)
    if diffs or checks:
        print(f"{name}: {len(diffs)} differences, {len(checks)} failed checks")
        return 1
    print(f"{name}: ok")
    return 0
