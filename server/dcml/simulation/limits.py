"""The limits a simulation keeps: a configuration's (`phi in [-0.6, 0.6]`) and an action's
(`v in [-0.8, 0.8]`).

A start outside a configuration's limits, and a constant action outside its own, are refused
before anything runs. During the run every engine checks, after each accepted step, the watched
values: each configuration with a finite limit that is not periodic (an algebraic one computed,
as reported), and each action given as an expression with a finite limit. The step where one
leaves its limits is integrated again with SciPy's event location (RK45 at the run's tolerances)
for the time of the crossing, so every engine reports the same crossing within the tolerances.
`on_limit` says what then happens: "stop" (the default; the trajectory ends at the crossing, and
`LimitError` carries it), "warn" (the run goes on; `simulate` gives a `LimitWarning` per value that
leaves, and `Trajectory.crossings` lists them), or "ignore" (nothing is watched, nothing refused).

A periodic configuration's range is where it wraps, not a limit: it is never left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..language import values
from ..language.model import Model
from ..language.values import interval, show
from .simulation_error import SimulationError

if TYPE_CHECKING:
    from .actions import Actions
    from .inputs import Scalar, SimulationInputs, Vector
    from .trajectory import Trajectory

POLICIES = ("stop", "warn", "ignore")


@dataclass(frozen=True)
class Limit:
    """One watched value: a configuration (its index in y) or an action (its index in u)."""

    kind: str  # "configuration" or "action"
    index: int
    name: str
    low: float
    high: float

    def value(self, y, u) -> float:
        return float(y[self.index] if self.kind == "configuration" else u[self.index])

    def inside(self, value: float) -> bool:
        """Also True for a value that is not finite: that is the engines' error to report (naming
        the action or equation), not a crossing of a limit."""
        return self.low <= value <= self.high or not math.isfinite(value)

    def margin(self, value: float) -> float:
        """> 0 inside, < 0 outside (NaN outside too)."""
        return min(value - self.low, self.high - value) if value == value else -math.inf

    @property
    def label(self) -> str:
        return f"the {self.kind} `{self.name}`"


@dataclass(frozen=True)
class Crossing:
    """A value leaving its limits: when (the located time), and the first value found outside
    (at the end of the step that left)."""

    limit: Limit
    time: float
    value: float

    @property
    def message(self) -> str:
        limit = self.limit
        return f"{limit.label} leaves its limits {interval(limit.low, limit.high)} at t = {self.time:.6g} s"


class LimitWarning(UserWarning):
    """A value left its limits during a simulation with on_limit="warn"."""


class LimitError(SimulationError):
    """A simulation with on_limit="stop" stopped where a value left its limits; `trajectory` is the
    run up to there (its last row at the crossing), `crossing` what left."""

    def __init__(self, crossing: Crossing, trajectory: Trajectory) -> None:
        message = f'{crossing.message}: the run stops there (on_limit = "warn", or --on-limit warn, lets it go on)'
        super().__init__(message, time=crossing.time, state=trajectory.final if len(trajectory) else {})
        self.crossing = crossing
        self.trajectory = trajectory


def check_policy(on_limit: object) -> str:
    if not isinstance(on_limit, str) or on_limit not in POLICIES:
        raise SimulationError(f"on_limit={on_limit!r}: choose one of {', '.join(map(repr, POLICIES))}")
    return on_limit  # type: ignore[return-value]


def watched(model: Model, actions: Actions) -> tuple[Limit, ...]:
    """The values a run watches (see the module docstring)."""
    found = []
    for i, (decl, (low, high)) in enumerate(zip(model.configs, model.config_bounds, strict=True)):
        if not decl.periodic and (math.isfinite(low) or math.isfinite(high)):
            found.append(Limit("configuration", i, decl.name, low, high))
    expressions = {i for s in actions.segments for i, v in enumerate(s.values) if not isinstance(v, float)}
    for j, (decl, (low, high)) in enumerate(zip(model.actions, model.action_bounds, strict=True)):
        if j in expressions and (math.isfinite(low) or math.isfinite(high)):
            found.append(Limit("action", j, decl.name, low, high))
    return tuple(found)


def check_constants(model: Model, actions: Actions) -> None:
    """A constant action outside its limits, refused by the core's rule (it would be so throughout
    its segment)."""
    for number, segment in enumerate(actions.segments, 1):
        for decl, value in zip(model.actions, segment.values, strict=True):
            if isinstance(value, float):
                try:
                    values.check_action(model, decl.name, value)
                except values.ValuesError as error:
                    where = "actions" if len(actions.segments) == 1 else f"schedule segment {number}"
                    raise SimulationError(f"{where}: {error}") from None


def refuse_start(problem: SimulationInputs, limit: Limit, value: float) -> SimulationError:
    """The error for `problem`'s start with `limit`'s value outside it: a configuration by the core
    binder's rule and words, as a scenario's (an algebraic one x0 did not give is "the computed"
    value), an action's expression by its value at t = 0."""
    if limit.kind == "configuration":
        computed = problem.model.is_algebraic(limit.name) and limit.name not in problem.given
        try:
            values.check_start(problem.model, {limit.name: value}, computed=(limit.name,) if computed else ())
        except values.ValuesError as error:
            return SimulationError(f"x0: {error}", time=0.0)
        raise AssertionError(f"`{limit.name}` = {value!r} is inside its limits")  # watched() keeps the same rule
    actions = problem.actions
    expression = actions.segments[actions.segment_at(0.0)].values[limit.index]
    text = f" = `{getattr(expression, 'text', expression)}`"
    return SimulationError(
        f"actions: `{limit.name}`{text} is {show(value)} at t = 0, outside its limits"
        f" {interval(limit.low, limit.high)}; change the expression (or the limits in the model)",
        time=0.0,
    )


@dataclass
class Watch:
    """One run's watch over `limits` (`watch(problem)`): the engine calls `step` after each
    accepted step (or `left` with what C found), then `finish` locates the crossings (after the
    run's clock: the repeat is not the run's time) and gives `crossings` and `stopped`."""

    problem: SimulationInputs
    limits: tuple[Limit, ...]
    policy: str
    crossings: list[Crossing] = field(default_factory=list)
    #: with "stop": the crossing the run stopped at, and every configuration (raw) there
    stopped: Crossing | None = None
    stop_state: Vector | None = None
    #: k -> (t0, y0, t1, value, y1, segment): limits[k] found outside at t1 after a step from (t0, y0)
    found: dict[int, tuple] = field(default_factory=dict)
    _scalar: Scalar | None = None

    def observe(self, t: float, y, segment: int | None = None) -> tuple[list[float], list[float]]:
        """(every configuration as reported, the actions) at time t in raw state y, with the
        actions of `segment` (None: the one holding at t; a step's end at a switch is judged with
        the segment of the step, the new segment's start on its own, as the engines do)."""
        problem = self.problem
        if self._scalar is None:
            self._scalar = problem.scalar()
        scalar, acts = self._scalar, problem.actions
        y = [float(v) for v in y]
        segment = acts.segment_at(t) if segment is None else segment
        u = acts.values(segment, t, y, problem.numeric.params, scalar.project)
        return (scalar.project(y, u) if problem.cache.projects else y), u

    def step(self, t0: float, y0, t1: float, y1, segment: int) -> bool:
        """After an accepted step of `segment` from (t0, raw y0) to (t1, raw y1), or at the start of
        a segment's piece (t0 == t1): note what left its limits; True when the run is to stop here."""
        y, u = self.observe(t1, y1, segment)
        for k, limit in enumerate(self.limits):
            if k not in self.found:
                value = limit.value(y, u)
                if not limit.inside(value):
                    self.left(k, t0, y0, t1, value, y1, segment)
        return self.policy == "stop" and bool(self.found)

    def left(self, k: int, t0: float, y0, t1: float, value: float, y1, segment: int) -> None:
        """`limits[k]` was found outside at t1 (value; raw state y1, None when unknown), after a
        step of `segment` from (t0, raw y0); only the first time counts."""
        self.found.setdefault(k, (t0, [float(v) for v in y0], t1, value, y1, segment))

    def finish(self) -> None:
        """Locate each crossing found: `crossings` in time order, and `stopped` (the first) with "stop"."""
        located = []
        for k, (t0, y0, t1, value, y1, segment) in sorted(self.found.items()):
            time, state = self.locate(self.limits[k], t0, y0, t1, segment)
            if state is None:
                time, state = t1, y1
            located.append((time, Crossing(self.limits[k], time, value), state))
        located.sort(key=lambda item: item[0])
        if self.policy == "stop" and located:
            _, self.stopped, self.stop_state = located[0]
            self.crossings = [self.stopped]
        else:
            self.crossings = [crossing for _, crossing, _ in located]

    def locate(self, limit: Limit, t0: float, y0, t1: float, segment: int):
        """(the time limit's value crosses out of its limits in (t0, t1], every raw configuration
        then): the step (of `segment`) integrated again from (t0, y0) by SciPy's RK45 with event
        location; (t0, y0) when t1 is t0 (a piece that starts outside)."""
        import dataclasses

        import numpy as np

        try:
            from scipy.integrate import solve_ivp
        except ImportError:  # the native engine runs without SciPy: the step's end is the answer
            return t1, None
        from .scipy_engine import NonFinite, functions

        problem = self.problem
        base = np.array([float(v) for v in y0])
        diff = list(problem.differential)
        local = dataclasses.replace(problem, y0=base)
        fun, _ = functions(local, segment)

        def full(z):
            y = base.copy()
            y[diff] = z
            return y

        def margin(t, z):
            y, u = self.observe(t, full(z), segment)
            return limit.margin(limit.value(y, u))

        margin.terminal, margin.direction = True, -1  # type: ignore[attr-defined]
        if not t1 > t0:
            return t0, base
        try:
            with np.errstate(all="ignore"):
                solution = solve_ivp(
                    fun, (t0, t1), base[diff], method="RK45", rtol=problem.rtol, atol=problem.atol, events=margin
                )
        except (NonFinite, SimulationError, ValueError, ArithmeticError):  # a bad value: the step's end
            return t1, None
        if solution.t_events and len(solution.t_events[0]):
            return float(solution.t_events[0][0]), full(solution.y_events[0][0])
        return t1, full(solution.y[:, -1])


def watch(problem: SimulationInputs) -> Watch | None:
    """The watch for a run of `problem`, or None when it watches nothing."""
    return Watch(problem, problem.limits, problem.on_limit) if problem.limits else None
