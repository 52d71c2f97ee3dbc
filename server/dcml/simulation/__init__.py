"""Simulation and batch propagation of DCML models (the README's "Simulation" section).

    import dcml
    from dcml.simulation import simulate, propagate
    model = dcml.load("examples/differential-drive.dcml").model("DifferentialDrive")
    tr = simulate(model, {"x": 0, "y": 0, "theta": 0}, {"u_l": 2.0, "u_r": 3.0}, 10.0, outputs=0.1)
    tr["x"], tr.final, tr.engine                  # columns by name, the last configuration, "native"
    tr.to_csv("run.csv"); tr.plot("run.png")
    run = prepare(model, {"u_l": 2.0, "u_r": 3.0}, 10.0, outputs=0.1)  # every input but the start checked once
    run.simulate({"x": 1, "y": 0, "theta": 0}), run.simulate(x0, params={...})  # = simulate(...), to the bit
    X = propagate(model, X0, U, dt=0.01, steps=100)  # N states at once, for sampling-based planners

A layer on `dcml.numeric` and the C backend: only the differential configurations are integrated,
the algebraic ones are computed by `project` at every output (so they never drift). Engines:
`scipy` (solve_ivp's solvers on the generated Python code, the reference) and `native` (the
model's generated C with a Dormand–Prince 5(4) or RK4 integrator in C, built at run time with the
system C compiler and cached per user). NumPy and SciPy are imported only when a simulation runs.
"""

from .actions import Actions
from .batch import propagate
from .engine import Prepared, prepare, simulate
from .limits import LimitError, LimitWarning
from .simulation_error import SimulationError
from .trajectory import Trajectory

__all__ = [
    "Actions",
    "LimitError",
    "LimitWarning",
    "Prepared",
    "SimulationError",
    "Trajectory",
    "prepare",
    "propagate",
    "simulate",
]
