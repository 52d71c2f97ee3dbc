"""The independent check of a plan: its controls simulated again from the start by the simulation
layer (an adaptive Dormand–Prince integration with tight tolerances, not the planner's fixed RK4
steps), and the simulated motion judged on its own — does it reach the goal, stay clear of every
obstacle, keep every constraint and bound — and compared with the planner's path."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from . import footprint, timing
from .planning_problem import PlanningProblem

#: Between two samples the rule does not clear, the motion is simulated again at PIECES points, and so on
#: DEPTH times (64**2 = 4,096 points per sample interval at the most) before the check gives up.
PIECES, DEPTH = 64, 2


@dataclass(frozen=True)
class Check:
    max_deviation: float  # the largest difference, over the planner's steps and the configurations `compared`
    reaches_goal: bool
    clear_of_obstacles: bool
    constraints_satisfied: bool  # the extra constraints and the bounds of the algebraic configurations
    goal_distance: float  # of the simulated end (≤ the tolerance: reached)
    first_problem: str | None  # the first failure, with its time
    compared: tuple[str, ...] = ()  # the configurations max_deviation covers (every one when the plan has steps)

    @property
    def passed(self) -> bool:
        return self.reaches_goal and self.clear_of_obstacles and self.constraints_satisfied

    def summary(self) -> dict[str, Any]:
        return {
            "passed": self.passed,
            "max_deviation": self.max_deviation,
            "compared": list(self.compared),
            "reaches_goal": self.reaches_goal,
            "clear_of_obstacles": self.clear_of_obstacles,
            "constraints_satisfied": self.constraints_satisfied,
            "goal_distance": self.goal_distance,
            "first_problem": self.first_problem,
        }


def schedule(
    problem: PlanningProblem, controls: list[tuple[list[float], float]]
) -> list[tuple[float, dict[str, float]]]:
    """The controls as the simulation layer's piecewise-constant schedule [(until, {action: value})]:
    a planner's whole steps as k·step, any other durations as they are (`timing.ends`)."""
    ends = timing.ends(controls, problem.table.step)
    return [(t, dict(zip(problem.action_names, v, strict=True))) for t, (v, _) in zip(ends, controls, strict=True)]


def check(
    problem: PlanningProblem,
    controls: list[tuple[list[float], float]],
    states: list[list[float]],
    substeps: int,
    full: Callable[[list[float]], list[float]] | None = None,
) -> Check:
    """Simulate `controls` again and judge the result at `substeps` points per propagation step (where
    the planner judged its motion); `states` are the planner's differential configurations at every
    propagation step, and `full(state)` the planner's every configuration (algebraic ones computed)
    from one. With `full` the deviation covers every configuration, without it the differential
    ones; `Check.compared` names them."""
    from ..simulation import SimulationError, simulate

    if not controls:
        return Check(0.0, problem.reaches(problem.start), True, True, problem.goal_distance(problem.start), None)
    from ..simulation.inputs import MAX_OUTPUTS

    pieces = schedule(problem, controls)
    t_end = pieces[-1][0]
    total = sum(timing.pieces(d, problem.table.step) for _, d in controls)
    if total * substeps + 1 > MAX_OUTPUTS:  # checked before the list of times is made
        why = f"its {total:,} steps of {substeps} points each are more than the {MAX_OUTPUTS:,} outputs a check takes"
        return Check(math.inf, False, False, False, math.inf, f"the plan was not checked: {why}")
    times = timing.sample_times(controls, problem.table.step, substeps)
    x0 = {problem.config_names[i]: problem.start[i] for i in problem.differential}
    try:
        trajectory = simulate(
            problem.model,
            x0,
            pieces,
            t_end,
            params=problem.params,
            method="RK45",
            rtol=1e-10,
            atol=1e-12,
            outputs=times,
            engine="auto",
            on_limit="ignore",  # judged below against the plan's bounds, which may differ from the model's limits
        )
    except SimulationError as e:
        return Check(math.inf, False, False, False, math.inf, f"simulating the plan again failed: {e.message}")
    compared = tuple(range(len(problem.config_names))) if full is not None else problem.differential
    deviation = 0.0
    for k, planned in enumerate(states[: total + 1]):
        row = trajectory.y[k * substeps]
        pairs = enumerate(full(list(planned))) if full is not None else zip(compared, planned, strict=True)
        for i, value in pairs:
            deviation = max(deviation, abs(problem.difference(i, float(row[i]), float(value))))
    clear = constraints = True
    first = None
    previous: tuple[float, list[float]] | None = None
    for t, row in zip(trajectory.t, trajectory.y, strict=True):
        y = [float(v) for v in row]
        hit, broken = problem.collision(y), problem.outside(y) or problem.broken(y)
        if hit is None and previous is not None and clear:  # the motion since the last sample (footprint.py's rule)
            hit = _between(problem, pieces, previous, (float(t), y), DEPTH)
        if hit or broken:
            first = first or f"t = {t:.3f} s: {hit or broken}"
        clear = clear and hit is None
        constraints = constraints and broken is None
        previous = (float(t), y) if hit is None else None
    end = [float(v) for v in trajectory.y[-1]]
    distance = problem.goal_distance(end)
    reaches = distance <= problem.table.tolerance
    if not reaches and first is None:
        first = f"the simulated end is {distance:.3g} from the goal (tolerance {problem.table.tolerance:g})"
    names = tuple(problem.config_names[i] for i in compared)
    return Check(deviation, reaches, clear, constraints, distance, first, names)


def _between(
    problem: PlanningProblem,
    pieces: list[tuple[float, dict[str, float]]],
    a: tuple[float, list[float]],
    b: tuple[float, list[float]],
    depth: int,
) -> str | None:
    """None when the motion from sample a to sample b (both allowed) is clear by the clearance rule,
    the interval simulated again more finely where the rule does not clear it; else why not."""
    from ..simulation import SimulationError, simulate

    (ta, ya), (tb, yb) = a, b
    if not footprint.judged(problem) or footprint.swept(problem, ya, yb):
        return None
    if depth == 0 or not tb > ta:
        return f"the motion from t = {ta:.6f} s to {tb:.6f} s may clip an obstacle (clearance not confirmed)"
    span = tb - ta
    later = [(until - ta, values) for until, values in pieces if until > ta]
    times = [min(span, span * k / PIECES) for k in range(PIECES + 1)]
    x0 = {problem.config_names[i]: ya[i] for i in problem.differential}
    try:
        fine = simulate(
            problem.model, x0, later, span, params=problem.params, method="RK45", rtol=1e-10, atol=1e-12,
            outputs=times, engine="auto", on_limit="ignore",
        )  # fmt: skip
    except SimulationError as e:
        return f"simulating the plan again from t = {ta:.3f} s failed: {e.message}"
    last = (ta, ya)
    for t, row in zip(fine.t[1:], fine.y[1:], strict=True):
        y = [float(v) for v in row]
        now = ta + float(t)
        why = problem.collision(y) or _outside(problem, y) or _between(problem, pieces, last, (now, y), depth - 1)
        if why:
            return why if why.startswith("the motion") else f"at t = {now:.6f} s: {why}"
        last = (now, y)
    return None


def _outside(problem: PlanningProblem, y: list[float]) -> str | None:
    """Whether a part of the robot leaves the workspace (the bounds are judged at the samples)."""
    return problem.outside(y) if problem.workspace is not None else None
