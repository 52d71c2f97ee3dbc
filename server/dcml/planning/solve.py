"""The OMPL part: a control `SimpleSetup` from a `PlanningProblem`, solved under a termination condition,
and what came out as plain data. OMPL is imported here only, inside the functions.

Facts of the OMPL 2 wheel's bindings (nanobind) this relies on, detected rather than assumed from a
version: no ODESolver, so the propagator is a Python callable OMPL calls once per step (it may pass
the same object as `start` and `result`: everything is read before anything is written);
`oc.SST` and `oc.PDST` may have no constructor; only some planners have `setGoalBias`, and that
needs a `GoalSampleableRegion`; `ou.RNG.setSeed` takes effect once per process, before any planner.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from .plan_errors import MISSING_OMPL, PlanError
from .planning_problem import PlanningProblem
from .propagator import StatePropagator

#: scenario's name → OMPL's control planner class
CLASSES = {"kpiece": "KPIECE1", "rrt": "RRT", "est": "EST", "sst": "SST", "pdst": "PDST"}
#: The planner keeps this much more clearance (and room inside every constraint) than the check
#: asks for, so that the check's own integration, a few 1e-6 away, does not land on the boundary.
MARGIN = 1e-4
_SEEDED: list[int] = []  # the seed this process's OMPL took (it takes one, once)
_EPSILON = sys.float_info.epsilon  # RealVectorStateSpace::satisfiesBounds's slack


def ompl() -> tuple[ModuleType, ModuleType, ModuleType]:
    """(base, control, util) of OMPL, or PlanError naming the `plan` extra."""
    try:
        from ompl import base, control, util
    except ImportError:
        raise PlanError(MISSING_OMPL) from None
    return base, control, util


def available_planners() -> tuple[str, ...]:
    """The planners this OMPL build constructs (sst and pdst have no constructor in some builds)."""
    ob, oc, _ = ompl()
    space = ob.RealVectorStateSpace(1)
    bounds = ob.RealVectorBounds(1)
    bounds.setLow(0, 0.0)
    bounds.setHigh(0, 1.0)
    space.setBounds(bounds)
    si = oc.SpaceInformation(space, oc.RealVectorControlSpace(space, 1))
    found = []
    for name, cls in CLASSES.items():
        try:
            getattr(oc, cls)(si)
        except (TypeError, AttributeError):
            continue
        found.append(name)
    return tuple(found)


def seed(value: int) -> str | None:
    """Seed OMPL's random numbers; None when that took effect, else why not. OMPL takes a seed
    only before it first draws a random number, so once per process in practice."""
    _, _, ou = ompl()
    if not _SEEDED:
        level = ou.getLogLevel()
        ou.setLogLevel(ou.LOG_NONE)  # a refused seed is reported here, not on OMPL's log
        ou.RNG.setSeed(value)
        ou.setLogLevel(level)
        if ou.RNG.getSeed() == value:
            _SEEDED.append(value)
            return None
    taken = f" (it took {_SEEDED[0]})" if _SEEDED else ""
    return f"OMPL takes one seed per process{taken}: seed {value} is not used; plan in a new process to repeat a plan"


@dataclass
class Solution:
    """What the planner gave, as plain numbers."""

    status: str
    exact: bool
    found: bool  # a path (exact or approximate) exists
    time: float
    controls: list[tuple[list[float], float]]  # (action values, duration [s])
    states: list[list[float]]  # differential configurations at every propagation step (start included)
    tree: list[tuple[list[float], list[float]]]  # edges (from, to) between differential configurations
    tree_size: int
    goal_distance: float
    note: str | None = None  # e.g. a goal bias the chosen planner does not use


def solve(
    problem: PlanningProblem,
    stepper: StatePropagator,
    planner: str,
    time_limit: float,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float, str], None] | None = None,
    strict_bias: bool = True,
) -> Solution:
    """Plan; `strict_bias`: a goal bias the planner cannot take is an error (the scenario chose
    both), else a note (the caller chose another planner than the scenario's)."""
    ob, oc, ou = ompl()
    ou.setLogLevel(ou.LOG_ERROR)
    table = problem.table
    nd = len(problem.differential)
    space = _state_space(ob, problem)
    m = max(1, len(problem.action_names))
    controls = _control_space(ob, oc, space, problem, m)
    setup = oc.SimpleSetup(controls)
    si = setup.getSpaceInformation()

    def propagate(start: Any, control: Any, duration: float, result: Any) -> None:
        z = [start[k] for k in range(nd)]  # all of start first: OMPL may pass result as start
        u = [control[j] for j in range(m)]
        end = stepper.step(z, u, duration)
        if stepper.refused:  # a substep hits something: NaN, which the validity checker refuses
            end = [math.nan] * nd
        for k, v in enumerate(end):
            result[k] = v

    bounds = [(low - _EPSILON, high + _EPSILON) for low, high in problem.state_bounds]  # as OMPL's own check

    def valid(state: Any) -> bool:
        # not si.satisfiesBounds: si keeps this function, so a reference to si here would be a cycle
        # through C++ that Python's collector cannot see, and every plan's tree would stay in memory
        z = [state[k] for k in range(nd)]
        return (
            all(map(math.isfinite, z))
            and all(low <= v <= high for v, (low, high) in zip(z, bounds, strict=True))
            and stepper.allowed(z)
        )

    setup.setStatePropagator(propagate)
    setup.setStateValidityChecker(valid)
    si.setPropagationStepSize(table.step)
    si.setMinMaxControlDuration(*table.control_duration)
    goal = _goal(ob, ou, si, problem, stepper, nd)
    start = space.allocState()
    for k, i in enumerate(problem.differential):
        start[k] = problem.start[i]
    setup.addStartState(start)
    setup.setGoal(goal)
    chosen, note = _planner(oc, si, planner, table.goal_bias, goal, strict_bias)
    setup.setPlanner(chosen)
    setup.setup()
    began = time.monotonic()
    last = [began]

    def stop() -> bool:
        now = time.monotonic()
        if progress is not None and now - last[0] >= 0.1:
            last[0] = now
            progress(min(1.0, (now - began) / time_limit), f"{planner}: {stepper.count} propagations")
        return now - began >= time_limit or (should_stop is not None and bool(should_stop()))

    status = setup.solve(ob.PlannerTerminationCondition(stop))
    elapsed = time.monotonic() - began
    text = status.asString()
    exact = status.getStatus() == ob.PlannerStatus.EXACT_SOLUTION
    found = setup.haveSolutionPath()
    plain_controls: list[tuple[list[float], float]] = []
    states: list[list[float]] = []
    distance = math.inf
    if found:
        path = setup.getSolutionPath()
        for i in range(path.getControlCount()):
            c = path.getControl(i)
            plain_controls.append(([c[j] for j in range(len(problem.action_names))], path.getControlDuration(i)))
        dense = oc.PathControl(path)
        dense.interpolate()
        states = [[s[k] for k in range(nd)] for s in (dense.getState(i) for i in range(dense.getStateCount()))]
        distance = problem.goal_distance(stepper.full(states[-1]))
    tree, size = _tree(ob, si, setup, nd)
    return Solution(text, exact, found, elapsed, plain_controls, states, tree, size, distance, note)


def _state_space(ob: ModuleType, problem: PlanningProblem) -> Any:
    """The differential configurations, within their bounds, named."""
    nd = len(problem.differential)
    space = ob.RealVectorStateSpace(nd)
    bounds = ob.RealVectorBounds(nd)
    for k, (low, high) in enumerate(problem.state_bounds):
        bounds.setLow(k, low)
        bounds.setHigh(k, high)
    space.setBounds(bounds)
    for k, i in enumerate(problem.differential):
        space.setDimensionName(k, problem.config_names[i])
    _projection(ob, space, problem)
    return space


def _control_space(ob: ModuleType, oc: ModuleType, space: Any, problem: PlanningProblem, m: int) -> Any:
    """The actions within their limits (one fixed dimension for a model without actions)."""
    controls = oc.RealVectorControlSpace(space, m)
    bounds = ob.RealVectorBounds(m)
    for j, (low, high) in enumerate(problem.control_bounds or [(0.0, 0.0)]):
        bounds.setLow(j, low)
        bounds.setHigh(j, high)
    controls.setBounds(bounds)
    return controls


def _projection(ob: ModuleType, space: Any, problem: PlanningProblem) -> None:
    """KPIECE and EST grow their trees over a projection of the state: the robot's place in the
    plane (its first point's configurations, when both are differential) rather than OMPL's
    default, a random linear projection."""
    position = {i: k for k, i in enumerate(problem.differential)}
    for pair in (*problem.points[:1], problem.plane):
        if pair is not None and all(i in position for i in pair):
            components = [position[i] for i in pair]
            space.registerDefaultProjection(ob.RealVectorOrthogonalProjectionEvaluator(space, components))
            return


def _planner(
    oc: ModuleType, si: Any, name: str, goal_bias: float | None, goal: Any, strict: bool
) -> tuple[Any, str | None]:
    try:
        planner = getattr(oc, CLASSES[name])(si)
    except (TypeError, AttributeError):
        offered = ", ".join(available_planners())
        raise PlanError(
            f"planner `{name}`: this OMPL build cannot construct {CLASSES[name]} from Python; choose one of {offered}"
        ) from None
    if goal_bias is not None:
        if not hasattr(planner, "setGoalBias"):
            if strict:
                raise PlanError(f"planner `{name}` takes no goal bias in this OMPL build; leave plan.goal_bias out")
            return planner, f"planner `{name}` has no goal bias: plan.goal_bias is not used"
        if not goal.couldSample():
            raise PlanError(
                "plan.goal_bias needs a goal OMPL can sample: one over differential configurations only; "
                "leave goal_bias out"
            )
        planner.setGoalBias(goal_bias)
    return planner, None


def _goal(ob: ModuleType, ou: ModuleType, si: Any, problem: PlanningProblem, stepper: StatePropagator, nd: int) -> Any:
    """A goal region (`distanceGoal ≤ tolerance`), which samples itself when it names differential
    configurations only (a goal over algebraic ones, e.g. BART's x and y, cannot be sampled)."""
    position = {i: k for k, i in enumerate(problem.differential)}
    sampleable = all(i in position for i, _ in problem.goal)
    tolerance, heading = problem.table.tolerance, problem.table.heading_tolerance

    class Goal(ob.GoalSampleableRegion):
        def __init__(self) -> None:
            super().__init__(si)
            self.setThreshold(tolerance)
            self.sampler = si.allocStateSampler()
            self.rng = ou.RNG()  # seeded from OMPL's seed, so a seeded plan repeats

        def distanceGoal(self, state: Any) -> float:
            return problem.goal_distance(stepper.full([state[k] for k in range(nd)]))

        def sampleGoal(self, state: Any) -> None:
            self.sampler.sampleUniform(state)
            for i, value in problem.goal:
                spread = 0.99 * (heading if problem.periodic[i] else tolerance / math.sqrt(len(problem.goal)))
                low, high = problem.state_bounds[position[i]]
                state[position[i]] = min(high, max(low, value + self.rng.uniformReal(-spread, spread)))

        def maxSampleCount(self) -> int:
            return 2**31 - 1 if sampleable else 0

        def couldSample(self) -> bool:
            return sampleable

    return Goal()


def _tree(ob: ModuleType, si: Any, setup: Any, nd: int) -> tuple[list[tuple[list[float], list[float]]], int]:
    data = ob.PlannerData(si)
    setup.getPlannerData(data)
    count = data.numVertices()
    vertices = [[s[k] for k in range(nd)] for s in (data.getVertex(i).getState() for i in range(count))]
    edges = [(vertices[i], vertices[j]) for i in range(count) for j in data.getEdges(i)]
    return edges, count
