"""hydtune from Python: the deploy runtime and the simulator (docs/deploy-c-python.md).

Runtime(controller_file, use="controller") runs a tuned controller file as deploy::Runtime
does (the same commands, bit for bit): .start(x=, pc=, ps=, xv=), .step(t, reference=[6], x=,
pc=, ps=, xv=, pa=, pb=) -> (u, faults), .step_setpoint(t, setpoint, x=, ...), .sample_period.
Units are SI; a channel the rig does not measure is NaN (the default).

simulate(experiment_file, controller="", out=None) -> {run: {column: numpy array}}: the columns
of the run CSVs `hydtune simulate` writes ("<run>_measured" for the sensors' view). Bad input
raises ValueError (hydtune.InputError), a numerical failure RuntimeError.
"""
from ._hydtune import (InputError, NumericalError, Runtime, RuntimeOptions, __version__,
                       fault_names, simulate)

__all__ = ["InputError", "NumericalError", "Runtime", "RuntimeOptions", "__version__",
           "fault_names", "simulate"]
