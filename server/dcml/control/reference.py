"""A reference trajectory for a tracking law: actions held over steps of `dt` and the states they give,
re-simulated with the model's generated step, so that the reference is a trajectory of the discrete
model the law is made for (x_ref[k + 1] = Φ(x_ref[k], u_ref[k]) exactly, in the step's arithmetic).

A plan's controls (durations of any length: an optimized plan's are not whole steps) are resampled
onto the uniform grid, each step taking the control in force at its middle; a schedule's actions
(numbers or expressions of t and the state) are evaluated at each step's start on the reference
itself. Either way the states are computed again from the start, never copied from the source.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .track_request import MAX_SUBSTEPS

#: The most steps a reference holds: its gains are N × m × n doubles, in memory and in the exported
#: table (10^6 steps of a 9-configuration, 4-action model is 288 MB).
MAX_STEPS = 1_000_000
#: The most RK4 steps (control steps × substeps) a reference or a closed loop takes: about 10 s of C for
#: BART (1 µs a control step of 4 substeps), and far longer with NumPy; every input is bounded before work.
MAX_RK4_STEPS = 10_000_000


class ReferenceError(ValueError):
    """The reference cannot be made (no controls, too many steps, a non-finite state); the message says
    why, `key` which value is at fault when it is the step ("dt") or the substeps ("substeps")."""

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.key = key


@dataclass(frozen=True)
class Reference:
    """States x_ref (N + 1, n) at t0 + k·dt and actions u_ref (N, m) held over each step; each step is
    `substeps` steps of the model's RK4 step of dt / substeps."""

    t0: float
    dt: float
    substeps: int
    x_ref: np.ndarray
    u_ref: np.ndarray
    source: str  # "plan", "schedule", …: where the actions came from
    #: the steps of the reference as it was made, before `extend` added its rest (None: all of them)
    made_steps: int | None = None

    @property
    def steps(self) -> int:
        return len(self.u_ref)

    @property
    def t_end(self) -> float:
        return self.t0 + self.dt * self.steps

    @property
    def own_steps(self) -> int:
        """The steps of the reference as made (without those `extend` added)."""
        return self.steps if self.made_steps is None else self.made_steps


def stepper(numeric, dt: float, substeps: int) -> Callable:
    """One control step of the discrete model: (X (..., n), U (..., m)) -> X⁺, `substeps` RK4 steps
    of dt / substeps with U held (the generated step, which projects after each)."""
    kernel = numeric.step_kernel("step_rk4")
    h = dt / substeps

    def step(X, U):
        for _ in range(substeps):
            X = kernel(X, U, h)
        return X

    return step


def resimulate(numeric, x0, u_ref, dt: float, substeps: int = 1) -> np.ndarray:
    """The states (N + 1, n) from x0 (projected) under the actions u_ref (N, m), each held over a step."""
    u_ref = np.asarray(u_ref, dtype=float)
    step = stepper(numeric, dt, substeps)
    X = np.empty((len(u_ref) + 1, numeric.n))
    x = numeric.project(np.asarray(x0, dtype=float)[None, :], u_ref[:1] if len(u_ref) else None)
    X[0] = x[0]
    with np.errstate(all="ignore"):
        for k in range(len(u_ref)):
            x = step(x, u_ref[k : k + 1])
            X[k + 1] = x[0]
    bad = np.flatnonzero(~np.all(np.isfinite(X), axis=1))
    if len(bad):
        raise ReferenceError(f"the reference's state is not finite at step {bad[0]} (t = {bad[0] * dt:g} s)")
    return X


def check_grid(duration: float, dt: float, substeps: int) -> int:
    """The number of steps of dt that cover `duration` (the last one may reach past its end)."""
    if not (math.isfinite(dt) and dt > 0):
        raise ReferenceError(f"dt must be a number of seconds > 0, not {dt!r}", "dt")
    if not 1 <= substeps <= MAX_SUBSTEPS:
        raise ReferenceError(f"substeps must be a whole number from 1 to {MAX_SUBSTEPS}, not {substeps!r}", "substeps")
    steps = math.ceil(duration / dt - 1e-9)
    if steps < 1:
        raise ReferenceError(f"the reference lasts {duration:g} s, less than one step of {dt:g} s")
    if steps > MAX_STEPS:
        raise ReferenceError(
            f"{duration:g} s in steps of {dt:g} s is {steps:,} steps, more than a reference holds ({MAX_STEPS:,});"
            " take a longer dt",
            "dt",
        )
    if steps * substeps > MAX_RK4_STEPS:
        raise ReferenceError(
            f"{steps:,} steps of {substeps} substeps are more RK4 steps than a reference takes ({MAX_RK4_STEPS:,});"
            " take fewer substeps or a longer dt",
            "substeps",
        )
    return steps


def from_controls(
    numeric,
    x0,
    controls: Sequence[tuple[Sequence[float], float]],
    dt: float,
    substeps: int = 1,
    source: str = "plan",
) -> Reference:
    """A reference from piecewise-constant controls, (action values in ACTION order, duration [s])
    each, from x0 at t = 0: resampled onto steps of dt (each step takes the control in force at its
    middle) and re-simulated."""
    if not controls:
        raise ReferenceError("the plan has no controls: there is nothing to track")
    values = np.array([list(v) for v, _ in controls], dtype=float).reshape(len(controls), numeric.m)
    ends = np.cumsum([float(d) for _, d in controls])
    steps = check_grid(float(ends[-1]), dt, substeps)
    middles = (np.arange(steps) + 0.5) * dt
    index = np.minimum(np.searchsorted(ends, middles, side="right"), len(controls) - 1)
    u_ref = values[index]
    return Reference(0.0, dt, substeps, resimulate(numeric, x0, u_ref, dt, substeps), u_ref, source)


def from_plan(numeric, plan, dt: float, substeps: int = 1) -> Reference:
    """A reference from a `PlanResult`: its controls from its path's first state."""
    names = plan.action_names
    controls = [([values[a] for a in names], duration) for values, duration in plan.controls]
    source = "optimized plan" if getattr(plan, "phase", "planner") == "optimize" else "plan"
    return from_controls(numeric, plan.path[0], controls, dt, substeps, source)


def schedule(numeric, actions) -> Callable[[float, float, np.ndarray], list[float]]:
    """`actions_at` for `from_schedule` from a simulation's `Actions` (a scenario's [actions], bound):
    the piece in force at the step's middle, its expressions at the step's start and state."""
    p = numeric.params

    def project(y, u):
        return numeric.project(np.asarray(y, dtype=float), np.asarray(u, dtype=float))

    def actions_at(t: float, middle: float, x) -> list[float]:
        return actions.values(actions.segment_at(middle), t, x, p, project)

    return actions_at


def deviation(ref: Reference, times, path, periods) -> tuple[float, float]:
    """How far the reference is from a path (`times` (K,), `path` (K, n): a plan's, which it was made
    from), every configuration (a periodic one's difference wrapped by its period, 0 for the others):
    the largest difference at the path's times after its start that fall on the reference's steps (nan
    when none does: an optimized plan's), and the difference of their ends (the reference's own end)."""
    times = np.asarray(times, dtype=float)
    path = np.asarray(path, dtype=float)
    periods = np.asarray(periods, dtype=float)

    def wrapped(e):
        return np.where(periods > 0, np.mod(e + periods / 2, np.where(periods > 0, periods, 1.0)) - periods / 2, e)

    k = np.rint((times - ref.t0) / ref.dt)
    on = (np.abs(times - ref.t0 - k * ref.dt) <= 1e-9 * ref.dt) & (k >= 1) & (k <= ref.own_steps)
    on_steps = math.nan
    if on.any():
        on_steps = float(np.max(np.abs(wrapped(ref.x_ref[k[on].astype(int)] - path[on]))))
    end = float(np.max(np.abs(wrapped(ref.x_ref[ref.own_steps] - path[-1]))))
    return on_steps, end


def from_schedule(
    numeric,
    x0,
    actions_at: Callable[[float, float, np.ndarray], Sequence[float]],
    duration: float,
    dt: float,
    substeps: int = 1,
) -> Reference:
    """A reference from actions given as a function `actions_at(t, t_mid, x)` (the actions of the
    step from t in state x; `t_mid` the step's middle, which picks a schedule's piece), from x0 at t = 0."""
    steps = check_grid(duration, dt, substeps)
    step = stepper(numeric, dt, substeps)
    X = np.empty((steps + 1, numeric.n))
    U = np.empty((steps, numeric.m))
    x = np.asarray(x0, dtype=float)[None, :]
    with np.errstate(all="ignore"):
        for k in range(steps):
            t = k * dt
            U[k] = actions_at(t, t + dt / 2, x[0])
            if k == 0:
                x = numeric.project(x, U[:1])
            X[k] = x[0]
            x = step(x, U[k : k + 1])
        X[steps] = x[0]
    if not np.all(np.isfinite(U)):
        k = int(np.flatnonzero(~np.all(np.isfinite(U), axis=1))[0])
        raise ReferenceError(f"the schedule's actions are not finite at step {k} (t = {k * dt:g} s)")
    bad = np.flatnonzero(~np.all(np.isfinite(X), axis=1))
    if len(bad):
        raise ReferenceError(f"the reference's state is not finite at step {bad[0]} (t = {bad[0] * dt:g} s)")
    return Reference(0.0, dt, substeps, X, U, "schedule")


def extend(numeric, ref: Reference, t_end: float) -> Reference:
    """`ref` carried on to t_end (no change when it reaches it): at rest at its final state, with every
    action 0, where the model stands still so (f = 0 there, and 0 within the actions' limits: a robot
    parks at the end of its path), else with its last actions held and the states they give."""
    extra = math.ceil((t_end - ref.t_end) / ref.dt - 1e-9)
    if extra <= 0:
        return ref
    if ref.steps + extra > MAX_STEPS or (ref.steps + extra) * ref.substeps > MAX_RK4_STEPS:
        raise ReferenceError(
            f"t_end = {t_end:g} s is {ref.steps + extra:,} steps of {ref.dt:g} s ({ref.substeps} substeps each), more"
            f" than a closed loop takes ({MAX_STEPS:,} steps, {MAX_RK4_STEPS:,} RK4 steps)"
        )
    last = ref.x_ref[-1]
    zero = np.zeros(numeric.m)
    bounds = numeric.action_bounds
    rests = bool(np.all((bounds[:, 0] <= 0) & (bounds[:, 1] >= 0)))
    if rests:
        with np.errstate(all="ignore"):
            rate = numeric.f(last, zero)
        rests = bool(np.all(np.abs(rate) <= 1e-12 * np.maximum(1.0, np.abs(last))))
    if rests:
        u_more = np.zeros((extra, numeric.m))
        x_more = np.broadcast_to(last, (extra, numeric.n))
    else:
        u_more = np.broadcast_to(ref.u_ref[-1], (extra, numeric.m))
        x_more = resimulate(numeric, last, u_more, ref.dt, ref.substeps)[1:]
    return Reference(
        ref.t0,
        ref.dt,
        ref.substeps,
        np.vstack([ref.x_ref, x_more]),
        np.vstack([ref.u_ref, u_more]),
        ref.source,
        ref.own_steps,
    )
