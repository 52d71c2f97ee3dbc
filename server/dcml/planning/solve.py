"""The OMPL part: a control `SimpleSetup` from a `PlanningProblem`, solved under a termination condition,
and what came out as plain data. OMPL is imported here only, inside the functions.

Facts of the OMPL 2 wheel's bindings (nanobind) this relies on, detected rather than assumed from a
version: no ODESolver, so the propagator is a Python callable OMPL calls once per step (it may pass
the same object as `start` and `result`: everything is read before anything is written);
`oc.SST` and `oc.PDST` may have no constructor; only some planners have `setGoalBias`, and that
needs a `GoalSampleableRegion`; `ou.RNG.setSeed` takes effect once per process, before any planner.

The state space is a `CompoundStateSpace`: the intervals (differential configurations that are not
circles, `PlanningProblem.circular`) in one `RealVectorStateSpace`, each value times its distance weight, and one
`SO2StateSpace` per periodic configuration, weighted as a subspace — so the planners' distance is
the weighted Euclidean one over the intervals plus each angle's weighted difference the short way
round: `PlanningProblem.distance`, the one rule the C++ engine computes too. (Propagations per CPU
second on BART with the native engine, against the old real-vector space, three alternating runs of
5 s: RRT 0.53× with one weighted subspace per configuration, 0.70× with this layout; KPIECE 0.92×.
The Python callbacks cost about what they did: OMPL's C++ work per propagation grows with the
subspaces. The wheel's OMPL sees no `distance` overridden in Python, hence its own rule for both.)
The wheel reads a compound state's values one call each (`getValueAddressAtIndex`, about as fast as
indexing a real-vector state) and writes them in one (`copyFromReals`, which needs the space set up
first); `state[k]` is subspace k's own state (`[j]`, `.value`). The projection KPIECE and EST grow
their trees over is a Python `ProjectionEvaluator` reading `state[k]` rather than the space: the
space keeps its projection, so a reference back to the space would be a cycle through C++ that
Python's collector cannot see.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from .plan_errors import MISSING_OMPL, PlanError
from .planners import CPP_ONLY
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
    space, layout = state_space(ob, problem)
    read, write = access(space, layout)
    m = max(1, len(problem.action_names))
    controls = _control_space(ob, oc, space, problem, m)
    setup = oc.SimpleSetup(controls)
    si = setup.getSpaceInformation()
    nd = len(problem.differential)
    refused = [math.nan] * nd

    def propagate(start: Any, control: Any, duration: float, result: Any) -> None:
        z = read(start)  # all of start first: OMPL may pass result as start
        u = [control[j] for j in range(m)]
        end = stepper.step(z, u, duration)
        write(result, refused if stepper.refused else end)  # a substep hits something: NaN, which valid refuses

    # as OMPL's own check of the intervals' bounds; every angle of a circle is in bounds
    bounds = [
        (k, low - _EPSILON, high + _EPSILON)
        for k, ((low, high), circle) in enumerate(zip(problem.state_bounds, layout.circular, strict=True))
        if not circle
    ]

    def valid(state: Any) -> bool:
        # not si.satisfiesBounds: si keeps this function, so a reference to si here would be a cycle
        # through C++ that Python's collector cannot see, and every plan's tree would stay in memory
        z = read(state)
        return all(map(math.isfinite, z)) and all(low <= z[k] <= high for k, low, high in bounds) and stepper.allowed(z)

    setup.setStatePropagator(propagate)
    setup.setStateValidityChecker(valid)
    si.setPropagationStepSize(table.step)
    si.setMinMaxControlDuration(*table.control_duration)
    goal = _goal(ob, ou, si, problem, stepper, layout, read, write)
    start = space.allocState()
    write(start, [problem.start[i] for i in problem.differential])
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
        states = [read(dense.getState(i)) for i in range(dense.getStateCount())]
        distance = problem.goal_distance(stepper.full(states[-1]))
    tree, size = _tree(ob, si, setup, read)
    return Solution(text, exact, found, elapsed, plain_controls, states, tree, size, distance, note)


@dataclass(frozen=True)
class Layout:
    """Where the differential configurations sit in OMPL's compound state, whose values run: the
    intervals (one `RealVectorStateSpace`, each value times its weight, so that the distance among
    them is the weighted Euclidean one), then one `SO2StateSpace` per circle (OMPL's angle in
    [-π, π], weighted as a subspace). `slots[k]`: configuration k's (flat index, offset, scale),
    its value = offset + OMPL's value · scale; `places[j]`: the same by flat index, for writing."""

    circular: tuple[bool, ...]
    slots: tuple[tuple[int, float, float], ...]
    places: tuple[tuple[int, float, float], ...]


def state_space(ob: ModuleType, problem: PlanningProblem) -> tuple[Any, Layout]:
    """The differential configurations as a compound space (set up, with its projection), and where they sit."""
    space = ob.CompoundStateSpace()
    weights, circular = problem.distance_weights, problem.circular
    reals = [k for k, circle in enumerate(circular) if not circle]
    circles = [k for k, circle in enumerate(circular) if circle]
    slots: list[tuple[int, float, float]] = [(0, 0.0, 1.0)] * len(circular)
    if reals:
        sub = ob.RealVectorStateSpace(len(reals))
        bounds = ob.RealVectorBounds(len(reals))
        for j, k in enumerate(reals):
            low, high = problem.state_bounds[k]
            bounds.setLow(j, low * weights[k])
            bounds.setHigh(j, high * weights[k])
            sub.setDimensionName(j, problem.config_names[problem.differential[k]])
            slots[k] = (j, 0.0, 1.0 / weights[k])
        sub.setBounds(bounds)
        space.addSubspace(sub, 1.0)
    for j, k in enumerate(circles, start=len(reals)):
        low, high = problem.model.config_bounds[problem.differential[k]]
        scale = (high - low) / math.tau  # 1 for the usual [-π, π)
        sub = ob.SO2StateSpace()
        sub.setName(problem.config_names[problem.differential[k]])
        space.addSubspace(sub, weights[k] * scale)  # OMPL's SO2 distance is in its own radians
        slots[k] = (j, (low + high) / 2, scale)
    places = sorted((j, k, offset, scale) for k, (j, offset, scale) in enumerate(slots))
    layout = Layout(circular, tuple(slots), tuple((k, offset, scale) for _, k, offset, scale in places))
    _projection(ob, space, problem, layout)
    space.setup()  # before copyFromReals, which reads the locations setup computes
    return space, layout


def access(space: Any, layout: Layout) -> tuple[Callable[[Any], list[float]], Callable[[Any, Sequence[float]], None]]:
    """read(state) → the differential configurations' values; write(state, values). The values last
    written are read back as they were given (not through a division that may round them), so the
    validity checker and the goal, which read the propagator's result, find the propagator's own."""
    get, put, dims = space.getValueAddressAtIndex, space.copyFromReals, range(len(layout.slots))
    slots, places = layout.slots, layout.places
    last: list[list[float]] = [[], []]  # OMPL's values last written, and the configurations' they came from

    def read(state: Any) -> list[float]:
        flat = [get(state, j) for j in dims]
        if flat == last[0]:
            return list(last[1])
        return [offset + flat[j] * scale for j, offset, scale in slots]

    def write(state: Any, values: Sequence[float]) -> None:
        flat = [(values[k] - offset) / scale for k, offset, scale in places]
        put(state, flat)
        last[0], last[1] = flat, list(values)

    return read, write


def _control_space(ob: ModuleType, oc: ModuleType, space: Any, problem: PlanningProblem, m: int) -> Any:
    """The actions within their limits (one fixed dimension for a model without actions)."""
    controls = oc.RealVectorControlSpace(space, m)
    bounds = ob.RealVectorBounds(m)
    for j, (low, high) in enumerate(problem.control_bounds or [(0.0, 0.0)]):
        bounds.setLow(j, low)
        bounds.setHigh(j, high)
    controls.setBounds(bounds)
    return controls


def _projection(ob: ModuleType, space: Any, problem: PlanningProblem, layout: Layout) -> None:
    """KPIECE and EST grow their trees over a projection of the state: the robot's place in the
    plane (its first point's configurations, or the plot's, when both are differential), else its
    first two intervals (or configurations); cells of a 20th of each one's span, as OMPL's own."""
    position = {i: k for k, i in enumerate(problem.differential)}
    pairs = [pair for pair in (*problem.points[:1], problem.plane) if pair is not None]
    chosen = next(([position[i] for i in pair] for pair in pairs if all(i in position for i in pair)), None)
    if chosen is None:
        chosen = sorted(range(len(layout.circular)), key=lambda k: layout.circular[k])[:2]
    reals = len(layout.circular) - sum(layout.circular)  # the intervals' subspace holds the first values
    # (j, flat index) of each projected interval, (j, subspace) of each circle
    intervals = tuple((j, layout.slots[k][0]) for j, k in enumerate(chosen) if not layout.circular[k])
    circles = tuple((j, layout.slots[k][0] - reals + bool(reals)) for j, k in enumerate(chosen) if layout.circular[k])

    if not circles:  # OMPL's own, in C++: the intervals' subspace projected onto two of its values
        inner = ob.RealVectorOrthogonalProjectionEvaluator(space.getSubspace(0), [index for _, index in intervals])
        space.registerDefaultProjection(ob.SubspaceProjectionEvaluator(space, 0, inner))
        return

    class Projection(ob.ProjectionEvaluator):
        def getDimension(self) -> int:
            return len(chosen)

        def project(self, state: Any, out: Any) -> None:
            if intervals:
                values = state[0]
                for j, index in intervals:
                    out[j] = values[index]
            for j, subspace in circles:
                out[j] = state[subspace].value

    projection = Projection(space)
    bounds = ob.RealVectorBounds(len(chosen))
    for j, k in enumerate(chosen):
        low, high = problem.state_bounds[k]
        w = problem.distance_weights[k]
        low, high = (-math.pi, math.pi) if layout.circular[k] else (low * w, high * w)
        bounds.setLow(j, low)
        bounds.setHigh(j, high)
    projection.setBounds(bounds)  # OMPL infers the cells from them
    space.registerDefaultProjection(projection)


def _planner(
    oc: ModuleType, si: Any, name: str, goal_bias: float | None, goal: Any, strict: bool
) -> tuple[Any, str | None]:
    if name in CPP_ONLY:
        raise PlanError(
            f'planner `{name}` plans only on the C++ engine: write engine = "cpp" in [plan] (or --engine cpp)'
        )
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


def _goal(
    ob: ModuleType,
    ou: ModuleType,
    si: Any,
    problem: PlanningProblem,
    stepper: StatePropagator,
    layout: Layout,
    read: Callable[[Any], list[float]],
    write: Callable[[Any, Sequence[float]], None],
) -> Any:
    """A goal region (`distanceGoal ≤ tolerance`), which samples itself when it names differential
    configurations only (a goal over algebraic ones, e.g. BART's x and y, cannot be sampled):
    uniformly within each configuration's own tolerance, angles without one within
    heading_tolerance, the others in the ball of `tolerance`, each clamped to its bounds."""
    position = {i: k for k, i in enumerate(problem.differential)}
    sampleable = all(i in position for i, _ in problem.goal)
    tolerance, heading = problem.table.tolerance, problem.table.heading_tolerance
    own = dict(problem.goal_tolerances)
    ball = [(position.get(i), value) for i, value in problem.goal if i not in own and not problem.periodic[i]]
    boxed = [
        (position.get(i), value, own.get(i, heading)) for i, value in problem.goal if i in own or problem.periodic[i]
    ]
    # how each sampled value is brought back: a circle's wrapped (centre, period), an interval's clamped
    keep = []
    for k in sorted({k for k, *_ in [*ball, *boxed]} if sampleable else ()):
        low, high = problem.model.config_bounds[problem.differential[k]]
        keep.append(
            (k, True, (low + high) / 2, high - low) if layout.circular[k] else (k, False, *problem.state_bounds[k])
        )

    class Goal(ob.GoalSampleableRegion):
        def __init__(self) -> None:
            super().__init__(si)
            self.setThreshold(tolerance)
            self.sampler = si.allocStateSampler()
            self.rng = ou.RNG()  # seeded from OMPL's seed, so a seeded plan repeats

        def distanceGoal(self, state: Any) -> float:
            return problem.goal_distance(stepper.full(read(state)))

        def sampleGoal(self, state: Any) -> None:
            self.sampler.sampleUniform(state)
            z, rng = read(state), self.rng
            if ball:  # uniform in the ball: a Gaussian direction, a radius of density ∝ r^(n-1)
                direction = [rng.gaussian01() for _ in ball]
                norm = math.hypot(*direction) or 1.0
                radius = 0.99 * tolerance * rng.uniform01() ** (1 / len(ball)) / norm
                for (k, value), d in zip(ball, direction, strict=True):
                    z[k] = value + d * radius
            for k, value, spread in boxed:
                z[k] = value + rng.uniformReal(-0.99 * spread, 0.99 * spread)
            for k, circle, a, b in keep:
                z[k] = a + math.remainder(z[k] - a, b) if circle else min(b, max(a, z[k]))
            write(state, z)

        def maxSampleCount(self) -> int:
            return 2**31 - 1 if sampleable else 0

        def couldSample(self) -> bool:
            return sampleable

    return Goal()


def _tree(
    ob: ModuleType, si: Any, setup: Any, read: Callable[[Any], list[float]]
) -> tuple[list[tuple[list[float], list[float]]], int]:
    data = ob.PlannerData(si)
    setup.getPlannerData(data)
    count = data.numVertices()
    vertices = [read(data.getVertex(i).getState()) for i in range(count)]
    edges = [(vertices[i], vertices[j]) for i in range(count) for j in data.getEdges(i)]
    return edges, count
