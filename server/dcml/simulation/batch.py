"""`propagate`: N states at once through fixed steps (RK4 or Euler), for sampling-based planners.

Each step moves every configuration by the method's combination of f over the whole configuration
vector, then `project` recomputes the algebraic configurations and wraps the periodic ones: the
state after every step is consistent. The NumPy path runs the generated batch functions
(`dcml.numeric`); the native path a C kernel in the same run-time-built library as the native
integrator, one call for all states and steps.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..language.model import Model
from .errors import SimulationError

BATCH_METHODS = ("rk4", "euler")
BATCH_ENGINES = ("auto", "numpy", "native")


def propagate(
    model: Model,
    X0: Any,
    U: Any,
    dt: float,
    steps: int,
    *,
    params: Mapping[str, float] | Sequence[float] | None = None,
    method: str = "rk4",
    engine: str = "auto",
    trajectory: bool = False,
):
    """States after `steps` fixed steps of `dt`: X0 (N, n) every configuration (algebraic ones are
    recomputed), U (N, m) held, or (N, steps, m) one action per step (a single (m,) or (n,) row is
    broadcast). Returns (N, n), or (N, steps + 1, n) with `trajectory` (the start included).
    `engine`: "numpy", "native" or "auto" (native when a C compiler works). Non-finite values are
    not errors here: a state that meets one stays NaN, for the planner to discard."""
    import numpy as np

    from .problem import numeric_model

    if method not in BATCH_METHODS:
        raise SimulationError(f"unknown method `{method}` for propagate; choose rk4 or euler")
    if engine not in BATCH_ENGINES:
        raise SimulationError(f"unknown engine `{engine}` for propagate; choose one of {', '.join(BATCH_ENGINES)}")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
        raise SimulationError(f"steps={steps!r} must be a whole number ≥ 0")
    if isinstance(dt, bool) or not isinstance(dt, int | float) or not np.isfinite(dt) or dt <= 0:
        raise SimulationError(f"dt={dt!r} must be a finite number > 0")
    numeric = numeric_model(model, params)
    n, m = numeric.n, numeric.m
    X = np.atleast_2d(np.asarray(X0, dtype=float))
    if X.ndim != 2 or X.shape[1] != n:
        raise SimulationError(f"X0 must have shape (N, {n}) (every configuration of `{model.name}`), got {X.shape}")
    N = X.shape[0]
    U = np.asarray(U, dtype=float)
    if U.ndim == 1:
        U = np.broadcast_to(U, (N, m))
    if U.ndim == 2 and U.shape == (N, m):
        per_step = False
    elif U.ndim == 3 and U.shape == (N, steps, m):
        per_step = True
    else:
        raise SimulationError(f"U must have shape ({N}, {m}) or ({N}, {steps}, {m}), got {U.shape}")
    if engine == "auto" or engine == "native":
        from . import native

        why = native.unavailable()
        if why is None:
            return native.propagate(numeric, X, U, float(dt), steps, method, per_step, trajectory)
        if engine == "native":
            raise SimulationError(f"the native engine is unavailable: {why}; use engine='numpy'")
    return propagate_numpy(numeric, X, U, float(dt), steps, method, per_step, trajectory)


def propagate_numpy(numeric, X, U, dt: float, steps: int, method: str, per_step: bool, trajectory: bool):
    """The NumPy path (see `propagate`)."""
    import numpy as np

    f, project = numeric.f, numeric.project
    u = U if not per_step else None
    X = project(X, U[:, 0] if per_step else U)
    out = np.empty((X.shape[0], steps + 1, X.shape[1])) if trajectory else None
    if trajectory:
        out[:, 0] = X
    half, sixth = 0.5 * dt, dt / 6.0
    with np.errstate(all="ignore"):
        for k in range(steps):
            if per_step:
                u = U[:, k]
            k1 = f(X, u)
            if method == "euler":
                X = X + dt * k1
            else:
                k2 = f(X + half * k1, u)
                k3 = f(X + half * k2, u)
                k4 = f(X + dt * k3, u)
                X = X + sixth * (k1 + 2.0 * (k2 + k3) + k4)
            X = project(X, u)
            if trajectory:
                out[:, k + 1] = X
    return out if trajectory else X


def run_fixed_step(problem) -> Any:
    """`simulate` with method RK4 without the native engine: the same fixed steps on one state with
    NumPy, the actions evaluated at each step's start, outputs and switches landed on exactly."""
    import numpy as np

    from .diagnose import bad_value
    from .problem import RawRun, _actions_at

    numeric = problem.numeric
    h = problem.step
    y = problem.y0.copy()
    times, states = [0.0], [y.copy()]
    steps = 0
    requested = problem.times.tolist()
    for start, end, _segment in problem.actions.switches(0.0, problem.t_end):
        t = start
        stops = [x for x in requested if start < x < end] + [end]
        for stop in stops:
            while t < stop:
                step = h if t + h < stop - 1e-9 * h else stop - t
                u = np.asarray(_actions_at(problem.actions, numeric, t, y), dtype=float)
                new = rk4_step(numeric, y, u, step)
                if not np.all(np.isfinite(new)):
                    raise bad_value(problem, "numpy", t, y, "nonfinite", u=u)
                y, t = new, (stop if step == stop - t else t + step)
                steps += 1
            if stop in requested:
                times.append(t)
                states.append(y.copy())
    return RawRun(np.array(times), np.array(states), steps, 4 * steps)


def rk4_step(numeric, y, u, h: float):
    """One classical Runge–Kutta step of every configuration (not projected: the integrated
    values stay continuous; outputs are projected)."""
    f = numeric.f
    k1 = f(y, u)
    k2 = f(y + 0.5 * h * k1, u)
    k3 = f(y + 0.5 * h * k2, u)
    k4 = f(y + h * k3, u)
    return y + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
