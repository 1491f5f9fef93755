"""hydtune from Python: the deploy runtime, the simulator and the CLI's other pages
(docs/deploy-c-python.md).

Runtime(controller_file, use="controller") runs a tuned controller file as deploy::Runtime
does (the same commands, bit for bit): .start(x=, pc=, ps=, xv=), .step(t, reference=[6], x=,
pc=, ps=, xv=, pa=, pb=) -> (u, faults), .step_setpoint(t, setpoint, x=, ...), .sample_period,
.command_signal(u) (the command in the valve's signal units, .signal_unit "A" or "V").
Units are SI; a channel the rig does not measure is NaN (the default).

simulate(experiment_file, controller="", out=None) -> {run: {column: numpy array}}: the columns
of the run CSVs `hydtune simulate` writes ("<run>_measured" for the sensors' view).

analyze(controller_file, ...) -> analysis.json (+ "statespace"), check(controller_file, ...) ->
CHECK.json, optimize(tune_file, ...) -> the controller file, identify(model, logs, ...) -> the
identified plant file: each the file the CLI page writes, as a dict whose lists of numbers are
numpy arrays. Bad input raises ValueError (hydtune.InputError), a numerical failure
RuntimeError.
"""
from ._hydtune import (InputError, NumericalError, Runtime, RuntimeOptions, __version__,
                       analyze, check, fault_names, identify, optimize, simulate)

__all__ = ["InputError", "NumericalError", "Runtime", "RuntimeOptions", "__version__",
           "analyze", "check", "fault_names", "identify", "optimize", "simulate"]
