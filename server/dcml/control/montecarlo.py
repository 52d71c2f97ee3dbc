"""Monte Carlo of a tracking law under uncertainty: N runs at once on the batch engine, open loop and
closed loop side by side (`robustness`), as plain data (`RobustnessResult`).

Each law step k moves every run by one RK4 step of the law's dt (`simulation.batch.propagate`, each
run with its own drawn parameters). The action applied at step k is the law's action computed from
the state `delay` steps before (`TrackingLaw.actions(k - delay, X[k - delay])`; before the first
one arrives, the reference's own u_ref[k]), plus the step's actuation noise, saturated at the law's
action limits. The open loop is the same law with zero gains: the reference's actions replayed.
Both loops see the same draws (parameters, starts, noise).

A run **succeeds** when every state along it is allowed by the plan's rules and the motion between
two steps is clear (the planning layer's checker: `PlanningProblem.valid`, the clearance rule of
`planning.footprint`; in C through `dcml_plan_judge_rows` when a compiler works), and its state at
the reference's end lies in the goal region (`PlanningProblem.reaches`). Where the clearance rule
does not clear a step, the step is integrated again in 2, 4, … 64 pieces (as the planner's checker
does) and judged piece by piece; a step no piece count clears counts as a failure ("may clip").
Bodies' poses and constraints are judged with the nominal parameters. Without a plan, a run
succeeds when it stays finite.

The tracking error at step k: the weighted norm sqrt(Σ w_i e_i²) of the law's (wrapped) error, and
the position error in the plane, hypot(e_x, e_y); per step their mean, percentiles and worst over
the runs (a run that became NaN counts as infinitely far).
"""

from __future__ import annotations

import collections
import ctypes
import math
import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .law import TrackingLaw
from .uncertainty import Draws, Uncertainty, draw

if TYPE_CHECKING:
    from ..language.model import Model
    from ..planning.planning_problem import PlanningProblem

#: The percentiles of the error bands kept per step (the fan plot draws 5–95 and 25–75).
BANDS = (5.0, 25.0, 50.0, 75.0, 95.0)
#: A step the clearance rule does not clear is integrated again in up to 2**SPLITS pieces.
SPLITS = 6
#: What a failure code means (`dcml_plan_valid`'s codes, 5: the motion not cleared, 6: the goal missed).
FAILURES = {
    1: "outside the bounds or the workspace",
    2: "collision",
    3: "constraint broken",
    4: "not finite",
    5: "may clip an obstacle (clearance not confirmed)",
    6: "missed the goal region",
}


@dataclass(frozen=True)
class ErrorStats:
    """One error measure over time: per step (N + 1 rows) its mean, percentiles (BANDS) and worst."""

    mean: np.ndarray  # (steps + 1,)
    bands: np.ndarray  # (steps + 1, len(BANDS))
    worst: np.ndarray  # (steps + 1,)

    @property
    def p95(self) -> np.ndarray:
        return self.bands[:, BANDS.index(95.0)]

    def summary(self) -> dict[str, Any]:
        """The final step's mean / 95th percentile / worst, and each one's peak over time."""
        return {
            "final": {"mean": _num(self.mean[-1]), "p95": _num(self.p95[-1]), "worst": _num(self.worst[-1])},
            "peak": {"mean": _num(self.mean.max()), "p95": _num(self.p95.max()), "worst": _num(self.worst.max())},
        }


@dataclass(frozen=True)
class LoopResult:
    """One loop's runs: who succeeded, why the others failed (code, step), its errors over time."""

    name: str  # "open loop" or "closed loop"
    success: np.ndarray  # (N,) bool
    failure: np.ndarray  # (N,) int: 0 or a FAILURES code
    failure_step: np.ndarray  # (N,) int: the step of the first failure (-1: none)
    error: ErrorStats  # the weighted norm
    position: ErrorStats | None  # in the plane (None without x and y)
    paths: np.ndarray | None  # (sample, steps + 1, 2): a sample of the runs' paths in the plane
    seconds: float

    @property
    def runs(self) -> int:
        return len(self.success)

    @property
    def success_share(self) -> float:
        return float(np.mean(self.success))

    def summary(self) -> dict[str, Any]:
        counts = collections.Counter(int(c) for c in self.failure if c)
        return {
            "runs": self.runs,
            "success_share": self.success_share,
            "failures": {FAILURES[c]: n for c, n in sorted(counts.items())},
            "error": self.error.summary(),
            "position_error": None if self.position is None else self.position.summary(),
            "seconds": self.seconds,
            "runs_per_second": self.runs / self.seconds if self.seconds > 0 else None,
        }


@dataclass(frozen=True)
class RobustnessResult:
    """Open loop and closed loop (when the law has gains) over the same draws."""

    model_name: str
    config_names: tuple[str, ...]
    times: np.ndarray  # (steps + 1,)
    reference: np.ndarray | None  # (steps + 1, 2): the reference in the plane
    loops: tuple[LoopResult, ...]
    runs: int
    seed: int
    delay: int
    engine: str
    obstacles: tuple = ()  # the plan's obstacles ((kind, data), …), for the plot
    goal: tuple[float, float, float] | None = None  # (x, y, tolerance) in the plane, for the plot
    plane: tuple[str, str] | None = None

    def loop(self, name: str) -> LoopResult:
        return next(loop for loop in self.loops if loop.name == name)

    def summary(self) -> dict[str, Any]:
        return {
            "model": self.model_name,
            "runs": self.runs,
            "seed": self.seed,
            "delay_steps": self.delay,
            "steps": len(self.times) - 1,
            "dt": float(self.times[1] - self.times[0]) if len(self.times) > 1 else None,
            "engine": self.engine,
            "loops": {loop.name: loop.summary() for loop in self.loops},
        }


def _num(value: float) -> float | None:
    """A number for JSON (None for inf or NaN)."""
    value = float(value)
    return value if math.isfinite(value) else None


def open_loop(law: TrackingLaw) -> TrackingLaw:
    """The same reference with zero gains: the reference's actions replayed."""
    return replace(law, gains=np.zeros_like(law.gains))


def robustness(
    model: Model,
    law: TrackingLaw,
    uncertainty: Uncertainty,
    *,
    problem: PlanningProblem | None = None,
    engine: str = "auto",
    weights: np.ndarray | None = None,
    sample: int = 50,
    closed: bool | None = None,
) -> RobustnessResult:
    """The open loop and (when the law has a gain, or `closed` says so) the closed loop of `law`
    over `uncertainty.runs` runs of the same draws; `problem` the plan whose goal and obstacles
    judge them (None: success is staying finite); `weights` (n,) of the error's norm (default 1
    each); `sample` runs' paths kept for the plot; `engine` propagate's ("auto", "numpy", "native")."""
    from ..simulation import native
    from ..simulation.batch import MAX_STATE_STEPS

    loops = 2 if (bool(np.any(law.gains)) if closed is None else closed) else 1
    work = uncertainty.runs * law.steps * loops
    if work > MAX_STATE_STEPS:
        raise ValueError(
            f"{uncertainty.runs:,} runs × {law.steps:,} steps × {loops} loops are {work:,} run-steps, more than one"
            f" study takes ({MAX_STATE_STEPS:,}, hours of work): give fewer runs, or a shorter or coarser reference"
        )
    closed = loops == 2
    draws = draw(uncertainty, law.x_ref[0])
    n = len(law.config_names)
    weights = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
    plane = _plane(law, problem)
    if engine == "auto":
        engine = "native" if native.unavailable() is None else "numpy"
    judge = None if problem is None else Judge(model, problem, engine)
    loops = [("open loop", open_loop(law))] + ([("closed loop", law)] if closed else [])
    results = tuple(
        _run(name, model, which, uncertainty.delay, draws, judge, problem, engine, weights, plane, sample)
        for name, which in loops
    )
    obstacles = () if problem is None else tuple((o.kind, o.data) for o in problem.table.obstacles)
    return RobustnessResult(
        law.model_name, law.config_names, law.times, None if plane is None else law.x_ref[:, list(plane)],
        results, uncertainty.runs, uncertainty.seed, uncertainty.delay, engine, obstacles, _goal(problem, plane),
        None if plane is None else (law.config_names[plane[0]], law.config_names[plane[1]]),
    )  # fmt: skip


def _plane(law: TrackingLaw, problem: PlanningProblem | None) -> tuple[int, int] | None:
    if problem is not None and problem.plane is not None:
        return problem.plane
    names = law.config_names
    return (names.index("x"), names.index("y")) if "x" in names and "y" in names else None


def _goal(problem: PlanningProblem | None, plane: tuple[int, int] | None) -> tuple[float, float, float] | None:
    if problem is None or plane is None:
        return None
    goal = dict(problem.goal)
    if plane[0] not in goal or plane[1] not in goal:
        return None
    return goal[plane[0]], goal[plane[1]], problem.table.tolerance


def _run(
    name: str,
    model: Model,
    law: TrackingLaw,
    delay: int,
    draws: Draws,
    judge: Judge | None,
    problem: PlanningProblem | None,
    engine: str,
    weights: np.ndarray,
    plane: tuple[int, int] | None,
    sample: int,
) -> LoopResult:
    from ..simulation.batch import propagate

    began = time.perf_counter()
    N, S, dt = draws.starts.shape[0], law.steps, law.dt
    P = draws.params
    X = propagate(model, draws.starts, np.clip(law.u_ref[0], law.u_low, law.u_high), dt, 0, run_params=P, engine=engine)
    failure = np.zeros(N, dtype=np.int32)
    failure_step = np.full(N, -1)
    if judge is not None:
        judge.start(X, failure)
        failure_step[failure != 0] = 0
    error, position = Stats(S), None if plane is None else Stats(S)
    _measure(law, 0, X, weights, plane, error, position)
    kept = min(sample, N)
    paths = None if plane is None else np.empty((kept, S + 1, 2))
    if paths is not None:
        paths[:, 0] = X[:kept][:, list(plane)]
    computed: collections.deque = collections.deque(maxlen=delay + 1)
    noise = draws.noise()
    for k in range(S):
        computed.append(law.actions(k, X))
        if len(computed) == delay + 1:
            applied = computed[0]
        else:  # no measurement has come through the delay yet: the reference's own action
            applied = np.broadcast_to(np.clip(law.u_ref[k], law.u_low, law.u_high), (N, len(law.action_names)))
        U = np.clip(applied + next(noise), law.u_low, law.u_high)
        after = propagate(model, X, U, dt, 1, run_params=P, engine=engine)
        if judge is not None:
            before = failure.copy()
            judge.step(X, after, U, dt, P, failure)
            failure_step[(before == 0) & (failure != 0)] = k + 1
        X = after
        _measure(law, k + 1, X, weights, plane, error, position)
        if paths is not None:
            paths[:, k + 1] = X[:kept][:, list(plane)]
    finite = np.all(np.isfinite(X), axis=1)
    failure[(failure == 0) & ~finite] = 4
    failure_step[(failure_step < 0) & (failure != 0)] = S
    if problem is not None:
        missed = np.array([not problem.reaches(row) for row in X.tolist()]) & (failure == 0)
        failure[missed] = 6
        failure_step[missed] = S
    seconds = time.perf_counter() - began
    return LoopResult(
        name, failure == 0, failure, failure_step, error.done(), None if position is None else position.done(),
        paths, seconds,
    )  # fmt: skip


def _measure(law: TrackingLaw, k: int, X: np.ndarray, weights: np.ndarray, plane, error: Stats, position) -> None:
    e = law.error(k, X)
    error.add(k, np.sqrt(np.einsum("i,ni->n", weights, e * e)))
    if position is not None:
        position.add(k, np.hypot(e[:, plane[0]], e[:, plane[1]]))


class Stats:
    """An error's statistics over the runs, step by step (the runs' values are not kept)."""

    def __init__(self, steps: int) -> None:
        self.mean, self.worst = np.empty(steps + 1), np.empty(steps + 1)
        self.bands = np.empty((steps + 1, len(BANDS)))

    def add(self, k: int, values: np.ndarray) -> None:
        """Step k's values (N,); NaN counts as infinitely far."""
        values = np.where(np.isnan(values), np.inf, values)
        with np.errstate(invalid="ignore"):
            self.mean[k] = values.mean()
        self.bands[k] = np.percentile(values, BANDS)
        self.worst[k] = values.max()

    def done(self) -> ErrorStats:
        return ErrorStats(self.mean, self.bands, self.worst)


class Judge:
    """The plan's rules on one step of every run (`PlanningProblem.valid` and the clearance rule),
    in C when a compiler works (`native_checker`'s library with `dcml_plan_judge_rows`), else in
    Python; codes as `dcml_plan_valid`'s, 5 when the motion is not cleared."""

    def __init__(self, model: Model, problem: PlanningProblem, engine: str) -> None:
        self.model, self.problem, self.engine = model, problem, engine
        self.native = None
        if engine == "native":
            from ..planning import native_checker
            from ..simulation import cache, native

            numeric = cache.of(model).numeric(model, problem.params)
            lib = native.BatchKernel(numeric).lib
            self.params = (ctypes.c_double * max(1, len(numeric.params)))(*numeric.params)
            address = ctypes.cast(lib.handle.dcml_propagate, ctypes.c_void_p).value
            rules, self.arrays = native_checker.rules(problem, address, self.params)
            self.rules = ctypes.pointer(rules)
            self.native = native_checker.library(problem).handle.dcml_plan_judge_rows

    def codes(self, A: np.ndarray, B: np.ndarray, code: np.ndarray) -> None:
        """code[i] (0 before) set to the code of the step from A[i] to B[i]; rows with a code are skipped."""
        if self.native is not None:
            A, B = np.ascontiguousarray(A, dtype=float), np.ascontiguousarray(B, dtype=float)
            self.native(self.rules, len(B), A.ctypes.data, B.ctypes.data, 0.0, code.ctypes.data)
            return
        from ..planning import footprint

        problem = self.problem
        for i in np.flatnonzero(code == 0):
            a, b = A[i].tolist(), B[i].tolist()
            if not all(map(math.isfinite, b)):
                code[i] = 4
            elif problem.outside(b):
                code[i] = 1
            elif problem.collision(b):
                code[i] = 2
            elif problem.broken(b):
                code[i] = 3
            elif footprint.judged(problem) and not footprint.swept(problem, a, b):
                code[i] = 5

    def start(self, X: np.ndarray, failure: np.ndarray) -> None:
        """The runs' starts judged (no motion: A = B)."""
        self.codes(X, X, failure)

    def step(self, A: np.ndarray, B: np.ndarray, U: np.ndarray, dt: float, P: np.ndarray, failure: np.ndarray) -> None:
        """One step of every run judged into `failure`; a step the clearance rule does not clear is
        integrated again in 2, 4, … 2**SPLITS pieces, each piece judged."""
        from ..simulation.batch import propagate

        self.codes(A, B, failure)
        for i in np.flatnonzero(failure == 5):
            for level in range(1, SPLITS + 1):
                pieces = 1 << level
                path = propagate(
                    self.model, A[i : i + 1], U[i : i + 1], dt / pieces, pieces, run_params=P[i : i + 1],
                    engine=self.engine, trajectory=True,
                )[0]  # fmt: skip
                found = np.zeros(pieces, dtype=np.int32)
                self.codes(path[:-1], path[1:], found)
                real = found[(found != 0) & (found != 5)]
                if len(real):  # a state along the finer motion is refused: that is the failure
                    failure[i] = real[0]
                    break
                if not found.any():
                    failure[i] = 0
                    break


def replayed_law(
    model: Model, x0: dict[str, float], actions: Any, params: dict[str, float], t_end: float, dt: float
) -> TrackingLaw:
    """`actions` (what `simulate` takes) as a law with zero gains: the actions a nominal fixed-step
    simulation from `x0` has at the start of each step of `dt` to `t_end`, held over the step, and
    the reference their RK4 steps give (`propagate`, so the study's nominal run retraces it)."""
    from ..simulation import simulate
    from ..simulation.batch import propagate

    steps = max(1, round(t_end / dt))
    nominal = simulate(
        model, x0, actions, steps * dt, params=params, method="RK4", outputs=dt, on_limit="ignore"
    )  # fmt: skip
    u_ref = np.asarray(nominal.u[:steps], dtype=float)
    start = np.asarray(nominal.y[0], dtype=float)
    x_ref = propagate(model, start[None], u_ref[None], dt, steps, params=params, trajectory=True)[0]
    n, m = len(model.configs), len(model.actions)
    periods = np.array(
        [high - low if c.periodic else 0.0 for c, (low, high) in zip(model.configs, model.config_bounds, strict=True)]
    )
    limits = np.asarray(model.action_bounds, dtype=float).reshape(m, 2)
    return TrackingLaw(
        model.name, tuple(c.name for c in model.configs), tuple(a.name for a in model.actions), 0.0, dt,
        x_ref, u_ref, np.zeros((steps, m, n)), periods, limits[:, 0], limits[:, 1],
    )  # fmt: skip
