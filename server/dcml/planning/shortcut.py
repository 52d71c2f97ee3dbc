"""Shortcutting a plan: a stretch of its controls replaced by fewer or shorter ones (dropped,
merged into their duration-weighted mean, or cut short), the rest of the plan propagated again
from where the change leaves the robot with the planner's own `StatePropagator` (so validity is
judged by the same rules, margin included), and the plan ended at its first step inside the goal
region. A change is kept only when the new plan is valid, reaches the goal and costs less.

The tries are drawn from a seeded random generator and counted, not timed (the time budget only
cuts them short), so a seeded plan repeats."""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from . import cost as costs
from . import timing

if TYPE_CHECKING:
    from .planning_problem import PlanningProblem
    from .propagator import StatePropagator

Controls = list[tuple[list[float], float]]
#: OMPL's own slack on the state space's bounds (RealVectorStateSpace::satisfiesBounds)
_EPSILON = 2.220446049250313e-16
#: The goal region a re-propagated plan must end in, as a fraction of the tolerance: a little
#: inside, so that the check's integration (a few 1e-7 away) lands inside too.
_INSIDE = 1 - 1e-4
#: Tries when nothing follows the shortcut (see `run.TRIES_BEFORE_OPTIMIZING` for when the optimizer does).
TRIES = 300


@dataclass
class Candidate:
    """A plan: its controls, the differential configurations at every propagation step (start
    included), every configuration there, and its cost."""

    controls: Controls
    states: list[list[float]]
    full: list[list[float]]
    cost: float


def objective_cost(problem: PlanningProblem, objective: dict[str, float]) -> Callable[[Controls, list], float]:
    """The cost of (controls, full path) under `objective` (`dcml.planning.cost`)."""
    return lambda controls, full: costs.cost(objective, controls, full, problem.plane, problem.difference)


def inside_goal(problem: PlanningProblem, y: Sequence[float]) -> bool:
    return problem.goal_distance(y) <= problem.table.tolerance * _INSIDE


def propagate(
    problem: PlanningProblem, stepper: StatePropagator, z: Sequence[float], controls: Controls, stop_at_goal: bool
) -> tuple[Controls, list[list[float]], list[list[float]]] | None:
    """`controls` propagated from `z` in the plan's steps (`timing.pieces`), each judged by the
    propagator's rules and the state space's bounds; None when one is refused. `stop_at_goal`: the
    plan ends at its first step inside the goal region (its last control cut there). Returns the
    controls kept, the states (z first) and every configuration at each."""
    step = problem.table.step
    bounds = [(low - _EPSILON, high + _EPSILON) for low, high in problem.state_bounds]
    states, full, kept = [list(z)], [stepper.full(list(z))], []
    if stop_at_goal and inside_goal(problem, full[0]):
        return kept, states, full
    for values, duration in controls:
        k = timing.pieces(duration, step)
        h = duration / k
        for j in range(1, k + 1):
            z = stepper.step(z, values, h)
            if stepper.refused or not all(
                math.isfinite(v) and low <= v <= high for v, (low, high) in zip(z, bounds, strict=True)
            ):
                return None
            states.append(z)
            full.append(stepper.full(z))
            if stop_at_goal and inside_goal(problem, full[-1]):
                kept.append((list(values), j * h if j < k else duration))
                return kept, states, full
        kept.append((list(values), duration))
    return kept, states, full


def shortcut(
    problem: PlanningProblem,
    stepper: StatePropagator,
    plan: Candidate,
    price: Callable[[Controls, list], float],
    *,
    tries: int = TRIES,
    budget: float = math.inf,
    seed: int = 0,
    should_stop: Callable[[], bool] | None = None,
) -> Candidate:
    """The cheapest plan found from `plan` in `tries` changes (or `budget` seconds of this thread's
    processor time, or until `should_stop`); `plan` itself when none is cheaper. The plan's controls
    must last whole steps."""
    rng = random.Random(seed)
    # The budget is a safety, counted in this thread's processor time: on a loaded machine the wall
    # clock runs several times faster than the work, and a seeded plan must not depend on the load.
    began = time.thread_time()
    best = plan
    step = problem.table.step
    for _ in range(tries):
        if time.thread_time() - began > budget or (should_stop is not None and should_stop()):
            break
        n = len(best.controls)
        if n == 0:
            break
        starts = _starts(best, step)
        i = rng.randrange(n)
        j = min(n, i + rng.randint(1, 4))
        stretch = best.controls[i:j]
        move = rng.random()
        if move < 0.35:  # drop the stretch
            replacement: Controls = []
        elif move < 0.7:  # one control: the stretch's mean action, over all or part of its time
            total = sum(d for _, d in stretch)
            mean = [sum(v[a] * d for v, d in stretch) / total for a in range(len(stretch[0][0]))]
            steps = max(1, round(total / step * rng.choice((1.0, 0.75, 0.5, 0.25))))
            replacement = [(mean, steps * step)]
        else:  # cut the first control of the stretch short
            values, duration = stretch[0]
            k = timing.pieces(duration, step)
            if k < 2:
                continue
            replacement = [(values, rng.randint(1, k - 1) * step)]
            j = i + 1
        changed = [*replacement, *best.controls[j:]]
        tail = propagate(problem, stepper, best.states[starts[i]], changed, stop_at_goal=True)
        if tail is None:
            continue
        kept, states, full = tail
        if not inside_goal(problem, full[-1]):
            continue
        controls = [*best.controls[:i], *kept]
        path = [*best.full[: starts[i]], *full]
        value = price(controls, path)
        if value < best.cost:
            best = Candidate(controls, [*best.states[: starts[i]], *states], path, value)
    return best


def _starts(plan: Candidate, step: float) -> list[int]:
    """The index in `plan.states` where each control starts."""
    found, k = [], 0
    for _, duration in plan.controls:
        found.append(k)
        k += timing.pieces(duration, step)
    return found
