"""`simulate`: check the inputs once, choose the engine, run it, and report every configuration and
action at each output."""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

from ..language.model import Model
from .actions import Actions
from .errors import SimulationError
from .problem import NATIVE_METHODS, Problem, RawRun, build
from .trajectory import Trajectory

ENGINES = ("auto", "native", "scipy")


def simulate(
    model: Model,
    x0: Mapping[str, float] | Sequence[float],
    actions: Actions | Mapping[str, float | str] | Sequence[tuple[float, Mapping[str, float | str]]],
    t_end: float,
    *,
    params: Mapping[str, float] | Sequence[float] | None = None,
    method: str = "auto",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    outputs: float | Sequence[float] | None = None,
    engine: str = "auto",
) -> Trajectory:
    """Simulate `model` from `x0` (the differential configurations, by name or in order; algebraic
    ones may be given and must agree) under `actions` from t = 0 to `t_end`.

    `params` by name (the model's defaults fill the rest) or in PARAM order. `method`: "auto"
    (RK45), "RK45", "DOP853", "RK23", "LSODA", "Radau", "BDF" (SciPy) or "RK4" (fixed step, the
    output step). `outputs`: None (every solver step), an output step, or a list of times.
    `engine`: "native" (the model's C code and a C integrator, built once and cached), "scipy", or
    "auto" (native when a C compiler works and the method is one it has, else SciPy; the
    trajectory's `engine` and `engine_note` say which and why). Raises SimulationError."""
    import numpy as np

    if engine not in ENGINES:
        raise SimulationError(f"unknown engine `{engine}`; choose one of {', '.join(ENGINES)}")
    with np.errstate(all="ignore"):  # bad values are found and reported, not warned about
        problem = build(model, x0, actions, t_end, params=params, method=method, rtol=rtol, atol=atol, outputs=outputs)
        _check_start(problem)
        chosen, note, lib = _choose(problem, engine)
        started = time.perf_counter()
        raw = _run(problem, chosen, lib)
        wall = time.perf_counter() - started
        return _trajectory(problem, raw, chosen, note, wall)


def _check_start(problem: Problem) -> None:
    """f must be finite at the initial state (e.g. BART with both units at one point is singular)."""
    import numpy as np

    from .diagnose import bad_value
    from .problem import _actions_at

    u = np.asarray(_actions_at(problem.actions, problem.numeric, 0.0, problem.y0), dtype=float)
    f = problem.numeric.f(problem.y0, u)
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(u))):
        error = bad_value(problem, "the initial state", 0.0, problem.y0, "nonfinite", u=u)
        error.message = "the initial state is singular: " + error.message.split(": ", 1)[1]
        error.args = (error.message,)
        raise error


def _choose(problem: Problem, engine: str) -> tuple[str, str | None, Any]:
    """(engine, why, the native library when native): the library is built here, before the clock."""
    method = problem.method
    python_engine = "numpy" if method == "RK4" else "scipy"
    if engine == "scipy":
        return python_engine, None, None
    if engine == "auto" and method not in NATIVE_METHODS:
        return "scipy", f"the native engine has no {method}: used SciPy", None
    if method not in NATIVE_METHODS:
        raise SimulationError(
            f"the native engine has {', '.join(NATIVE_METHODS)}, not {method}: use engine='scipy' for {method}"
        )
    from . import native

    why = native.unavailable()
    if why is None:
        try:
            lib = native.prepare(problem)
        except native.BuildError as error:
            why = str(error)
        else:
            return "native", ("a C compiler works: used the native engine" if engine == "auto" else None), lib
    if engine == "native":
        raise SimulationError(f"the native engine is unavailable: {why}; use engine='scipy'")
    return python_engine, f"native engine unavailable ({why}): used {'NumPy' if method == 'RK4' else 'SciPy'}", None


def _run(problem: Problem, engine: str, lib: Any) -> RawRun:
    if engine == "native":
        from . import native

        return native.run(problem, lib)
    if engine == "numpy":
        from .batch import run_fixed_step

        return run_fixed_step(problem)
    from .scipy_engine import run

    return run(problem)


def _trajectory(problem: Problem, raw: RawRun, engine: str, note: str | None, wall: float) -> Trajectory:
    """Every configuration (algebraic ones from `project`) and the actions at each output."""
    import numpy as np

    numeric = problem.numeric
    acts = problem.actions
    evaluators = acts.evaluators()
    t, y = raw.t, raw.y
    if not problem.with_start:
        t, y = t[1:], y[1:]
    u = np.empty((len(t), numeric.m))
    p = numeric.params
    state_for_laws = numeric.project(y) if (acts.reads_state and len(t)) else y
    segment_of = np.searchsorted([s.until for s in acts.segments], t, side="right")
    segment_of = np.minimum(segment_of, len(acts.segments) - 1)
    for index, segment in enumerate(acts.segments):
        rows = np.flatnonzero(segment_of == index)
        if segment.constant:
            u[rows] = segment.values
            continue
        functions = evaluators[index]
        for k in rows.tolist():
            u[k] = [f(float(t[k]), state_for_laws[k], p) for f in functions]
    projected = numeric.project(y, u) if len(t) else y
    return Trajectory(
        t=np.ascontiguousarray(t),
        y=np.ascontiguousarray(projected),
        u=u,
        config_names=problem.config_names,
        action_names=acts.names,
        engine=engine,
        method=problem.method,
        steps=raw.steps,
        nfev=raw.nfev,
        wall_time=wall,
        engine_note=note,
        model_name=problem.model.name,
    )


__all__ = ["ENGINES", "SimulationError", "simulate"]
