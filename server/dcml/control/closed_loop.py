"""The closed loop: the model driven by a `TrackingLaw` from a start, in control steps of the law's dt
(the actions held over each, the model moved by `substeps` of its generated RK4 step), in C (the
native engine, `native_loop`) or with NumPy (the generated Python step), which give the same states
to rounding. The loop may run past the reference's end: the law then holds its last step
(`law.TrackingLaw`)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..simulation.native_build import BuildError
from .law import TrackingLaw
from .reference import MAX_RK4_STEPS, MAX_STEPS, stepper
from .track_request import LOOP_ENGINES


class LoopError(ValueError):
    """The closed loop cannot run (a bad engine, t_end, or start); the message says why."""


@dataclass(frozen=True)
class ClosedLoop:
    """States (K + 1, n) at `times` and actions (K, m) held over each step."""

    times: np.ndarray
    states: np.ndarray
    actions: np.ndarray
    engine: str
    wall_time: float  # the loop alone [s]
    engine_note: str | None = None  # why the native engine was not used, when "auto" fell back


def loop_steps(law: TrackingLaw, t_end: float | None) -> int:
    """The control steps from the law's t0 to t_end (default: the reference's end)."""
    if t_end is None:
        return law.steps
    if not math.isfinite(t_end) or t_end <= law.t0:
        raise LoopError(f"t_end must be later than the reference's start, t = {law.t0:g} s, not {t_end!r}")
    steps = math.ceil((t_end - law.t0) / law.dt - 1e-9)
    if steps > MAX_STEPS:
        raise LoopError(f"t_end = {t_end:g} s is {steps:,} steps of {law.dt:g} s, more than {MAX_STEPS:,}")
    return steps


def simulate_loop(
    numeric,
    law: TrackingLaw,
    x0,
    *,
    t_end: float | None = None,
    substeps: int = 1,
    engine: str = "auto",
) -> ClosedLoop:
    """The closed loop from x0 (every configuration; the algebraic ones are recomputed) until t_end
    (default: the reference's end), on `engine` ("native": C, "numpy", or "auto": native when a C
    compiler works)."""
    if engine not in LOOP_ENGINES:
        raise LoopError(f"unknown engine `{engine}`; choose one of {', '.join(LOOP_ENGINES)}")
    steps = loop_steps(law, t_end)
    if steps * substeps > MAX_RK4_STEPS:
        raise LoopError(f"{steps:,} steps of {substeps} substeps are more than {MAX_RK4_STEPS:,} RK4 steps")
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (numeric.n,):
        raise LoopError(f"the start must give every configuration ({numeric.n} values), not shape {x0.shape}")
    start = numeric.project(x0[None, :], law.actions(0, x0)[None, :])
    if not np.all(np.isfinite(start)):
        raise LoopError("the start is not finite")
    note = None
    if engine in ("auto", "native"):
        from . import native_loop

        why = native_loop.unavailable()
        if why is None:
            try:
                X, U, wall = native_loop.run(numeric.model, law, numeric.params, start, steps, substeps)
                return ClosedLoop(_times(law, steps), X[0], U[0], "native", wall)
            except BuildError as error:
                why = str(error)
        if engine == "native":
            raise LoopError(f"the native engine is unavailable: {why}; use engine='numpy'")
        note = f"native engine unavailable: {why}"
    began = time.perf_counter()
    X, U = numpy_loop(numeric, law, start, steps, substeps)
    return ClosedLoop(_times(law, steps), X[0], U[0], "numpy", time.perf_counter() - began, note)


def numpy_loop(numeric, law: TrackingLaw, X0: np.ndarray, steps: int, substeps: int):
    """The loop of `native_loop.run` with NumPy: states (runs, steps + 1, n), actions (runs, steps, m)
    from the projected starts X0 (runs, n), every run at once."""
    X0 = np.atleast_2d(X0)
    step = stepper(numeric, law.dt, substeps)
    X = np.empty((X0.shape[0], steps + 1, numeric.n))
    U = np.empty((X0.shape[0], steps, numeric.m))
    X[:, 0] = x = X0
    with np.errstate(all="ignore"):
        for k in range(steps):
            U[:, k] = u = law.actions(k, x)
            X[:, k + 1] = x = step(x, u)
    return X, U


def _times(law: TrackingLaw, steps: int) -> np.ndarray:
    return law.t0 + law.dt * np.arange(steps + 1)
