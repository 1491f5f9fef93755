"""The Python package against the C++ runtime and the CLI (run by CTest with /usr/bin/python3):
  python_test.py RECORDER HYDTUNE CONTROLLER.json EXPERIMENT.json [LIBHYDTUNE_RUNTIME.so]
- Runtime.step / step_setpoint replay hydtune_deploy_record's closed loops (the C++ runtime's
  commands, in hexadecimal) bit for bit, for the backstepping law and the PD baseline;
- so does the C ABI called through ctypes (when the .so is given);
- simulate(EXPERIMENT) equals the run CSVs `hydtune simulate` writes, value for value;
- Runtime.command_signal gives the command in the file's valve signal units.
"""
import csv
import ctypes
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

import hydtune

recorder, cli, controller, experiment = sys.argv[1:5]
so = sys.argv[5] if len(sys.argv) > 5 else None
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def record(use, mode, tmp):
    path = os.path.join(tmp, f"{use}_{mode}.csv")
    subprocess.run([recorder, controller, use, mode, path], check=True)
    with open(path) as f:
        return [{k: (int(v) if k == "faults" else float.fromhex(v)) for k, v in row.items()}
                for row in csv.DictReader(f)]


def replay_python(rows, use, mode):
    rt = hydtune.Runtime(controller, use=use)
    r0 = rows[0]
    rt.start(x=r0["x"], pc=r0["pc"], ps=r0["ps"], xv=r0["xv"], pa=r0["pa"], pb=r0["pb"])
    same = 0
    for r in rows:
        m = dict(x=r["x"], pc=r["pc"], ps=r["ps"], xv=r["xv"], pa=r["pa"], pb=r["pb"])
        if mode == "setpoint":
            u, faults = rt.step_setpoint(r["t"], r["setpoint"], **m)
        else:
            u, faults = rt.step(r["t"], [r[f"r{k}"] for k in range(6)], **m)
        if u.hex() != r["u"].hex() or faults != r["faults"]:
            print(f"  t={r['t']}: python {u.hex()} {faults}, C++ {r['u'].hex()} {r['faults']}")
            break
        same += 1
    return same


class Meas(ctypes.Structure):
    _fields_ = [(n, ctypes.c_double) for n in ("x", "pc", "ps", "xv", "pa", "pb")]


class Cmd(ctypes.Structure):
    _fields_ = [("u", ctypes.c_double), ("faults", ctypes.c_uint)]


def replay_ctypes(rows, use, mode):
    lib = ctypes.CDLL(so)
    lib.hydtune_runtime_load.restype = ctypes.c_void_p
    lib.hydtune_runtime_load.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p,
                                         ctypes.c_size_t]
    lib.hydtune_runtime_start.argtypes = [ctypes.c_void_p, ctypes.POINTER(Meas)]
    lib.hydtune_runtime_step.restype = Cmd
    lib.hydtune_runtime_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.POINTER(Meas),
                                         ctypes.POINTER(ctypes.c_double)]
    lib.hydtune_runtime_step_setpoint.restype = Cmd
    lib.hydtune_runtime_step_setpoint.argtypes = [ctypes.c_void_p, ctypes.c_double,
                                                  ctypes.POINTER(Meas), ctypes.c_double]
    lib.hydtune_runtime_free.argtypes = [ctypes.c_void_p]
    err = ctypes.create_string_buffer(512)
    h = lib.hydtune_runtime_load(controller.encode(), use.encode(), err, 512)
    check(h, f"ctypes load: {err.value}")
    meas = lambda r: Meas(r["x"], r["pc"], r["ps"], r["xv"], r["pa"], r["pb"])
    lib.hydtune_runtime_start(h, ctypes.byref(meas(rows[0])))
    same = 0
    for r in rows:
        if mode == "setpoint":
            c = lib.hydtune_runtime_step_setpoint(h, r["t"], ctypes.byref(meas(r)), r["setpoint"])
        else:
            ref = (ctypes.c_double * 6)(*[r[f"r{k}"] for k in range(6)])
            c = lib.hydtune_runtime_step(h, r["t"], ctypes.byref(meas(r)), ref)
        if c.u.hex() != r["u"].hex() or c.faults != r["faults"]:
            break
        same += 1
    lib.hydtune_runtime_free(h)
    return same


def check_simulate(tmp):
    out = os.path.join(tmp, "cli")
    subprocess.run([cli, "simulate", experiment, "--out", out, "--no-plots", "--no-report"],
                   check=True, stdout=subprocess.DEVNULL)
    runs = hydtune.simulate(experiment)
    csvs = sorted(f[:-4] for f in os.listdir(out) if f.endswith(".csv"))
    check(sorted(runs) == csvs, f"simulate's runs {sorted(runs)} vs the CLI's CSVs {csvs}")
    for name in csvs:
        with open(os.path.join(out, name + ".csv")) as f:
            reader = csv.reader(f)
            header = next(reader)
            data = np.array([[float(v) for v in row] for row in reader])
        cols = runs.get(name, {})
        check(list(cols) == header, f"{name}: columns {list(cols)} vs {header}")
        for i, c in enumerate(header):
            a = cols.get(c)
            ok = a is not None and a.shape == data[:, i].shape and np.array_equal(
                a, data[:, i], equal_nan=True)
            check(ok, f"{name}.{c}: simulate differs from the CLI's CSV")
        print(f"simulate: {name}: {len(header)} columns x {data.shape[0]} rows equal the CSV")


def check_valve_signal(tmp):
    """Runtime.command_signal: NaN and no unit without the file's "valve_signal"; with it the
    C++ runtime's u / rated_opening * rated_signal, clamped at the spool limit's signal."""
    rt = hydtune.Runtime(controller)
    check(rt.signal_unit is None and math.isnan(rt.command_signal(1e-3)),
          "no valve_signal: signal_unit None, command_signal NaN")
    with open(controller) as f:
        j = json.load(f)
    limit = j["saturation"]["spool_limit"]
    j["valve_signal"] = {"rated_signal": "10 V", "rated_opening": limit}
    path = os.path.join(tmp, "valve_signal.controller.json")
    with open(path, "w") as f:
        json.dump(j, f)
    rt = hydtune.Runtime(path)
    check(rt.signal_unit == "V" and rt.rated_signal == 10.0 and rt.rated_opening == limit,
          f"signal_unit {rt.signal_unit}, rated {rt.rated_signal}, opening {rt.rated_opening}")
    check(rt.command_signal(0.5 * limit) == 5.0, f"half the limit: {rt.command_signal(0.5 * limit)}")
    check(rt.command_signal(-2 * limit) == -10.0, "clamped at -10 V")
    j["valve_signal"] = {"rated_signal": 10, "rated_opening": limit}
    with open(path, "w") as f:
        json.dump(j, f)
    try:
        hydtune.Runtime(path)
        check(False, "a plain-number rated_signal was accepted")
    except ValueError as e:
        check("valve_signal.rated_signal" in str(e), f"the error names the key: {e}")
    print("Runtime.command_signal: ok")


with tempfile.TemporaryDirectory() as tmp:
    print("hydtune", hydtune.__version__)
    for use in ("controller", "pd_baseline"):
        for mode in ("setpoint", "reference"):
            rows = record(use, mode, tmp)
            faults = sum(1 for r in rows if r["faults"])
            check(faults > 0, f"{use} {mode}: the record has no faulted sample")
            n = replay_python(rows, use, mode)
            check(n == len(rows), f"Runtime {use} {mode}: {n} of {len(rows)} commands identical")
            print(f"Runtime {use} {mode}: {n} of {len(rows)} commands bit-identical "
                  f"({faults} faulted samples)")
            if so:
                n = replay_ctypes(rows, use, mode)
                check(n == len(rows), f"ctypes {use} {mode}: {n} of {len(rows)} identical")
                print(f"ctypes C ABI {use} {mode}: {n} of {len(rows)} commands bit-identical")
    rt = hydtune.Runtime(controller)
    check(rt.sample_period == 1e-3, f"sample_period {rt.sample_period}")
    try:
        hydtune.Runtime(controller, use="bogus")
        check(False, "use='bogus' was accepted")
    except ValueError as e:
        check("bogus" in str(e), f"the error names the use: {e}")
    check_valve_signal(tmp)
    check_simulate(tmp)

print("python_test:", "FAILED" if failures else "ok")
sys.exit(1 if failures else 0)
