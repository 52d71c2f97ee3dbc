"""`plan(problem)`: plan a bound problem (`planning.planning_problem.PlanningProblem`) with OMPL, check the plan by
simulating it again, and give a `PlanResult`. Reading a scenario and binding it to its model is the
caller's (`dcml.jobs.plan`); nothing here reads a file."""

from __future__ import annotations

import importlib.util
import math
import numbers
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Protocol

from . import cost, timing
from .plan_errors import PlanError
from .planners import CPP_ONLY, MAX_SEED, MAX_TIME_LIMIT, PLANNERS
from .request import DEFAULTS, FALLBACK_PLANNER
from .result import Phase, PlanResult

if TYPE_CHECKING:
    from .independent_check import Check
    from .planning_problem import PlanningProblem
    from .propagator import StatePropagator
    from .shortcut import Candidate
    from .solve import Solution


#: Each phase after the planner (shortcut, optimize) stops at the latest after this many time limits,
#: and never before MIN_PHASE_SAFETY seconds: a safety of the clock, not its budget (that is its work).
PHASE_SAFETY = 5.0
#: The plot draws at most this many of the tree's edges (evenly taken): the C++ engine grew a tree of
#: 175,673 states in 10 s, whose drawing took 19 s after a Ctrl-C (over 90 s on a loaded machine).
MAX_TREE_EDGES = 20_000
MIN_PHASE_SAFETY = 30.0
#: A planner's approximate solution ending within this many goal tolerances (`goal_distance`, in the
#: tolerance's units) is a near miss: it goes to the optimizer, whose goal constraints at the last node
#: can close the gap; it is reported solved only when the optimized plan passes the independent check.
NEAR_MISS = 3.0
#: The shortcut's tries when the optimizer follows it (300, its default, when none does): the optimizer
#: reaches the same plan from the planner's (unicycle, bug trap, seed 3: 20.927 s after 300, 50 or no
#: tries), and 300 tries cost 40 s of processor there against the optimizer's 15.
TRIES_BEFORE_OPTIMIZING = 40


class Figure(Protocol):
    """How the plan's plot is drawn (a scenario's `[plot]` table gives one)."""

    title: str | None
    size: tuple[float, float]
    dpi: int
    arrows: int


def default_planner(problem: PlanningProblem, in_cpp: bool) -> str:
    """The planner of a plan that chose none: DEFAULTS["planner"] (Syclop-RRT, chosen on the planning
    benchmark) where it plans — the C++ engine, a goal it can sample, the robot's x and y in the
    state, no goal bias — else FALLBACK_PLANNER (RRT)."""
    from . import cpp_engine

    chosen = DEFAULTS["planner"]
    if chosen in CPP_ONLY and not (
        in_cpp and problem.table.goal_bias is None and cpp_engine.syclop_unavailable(problem) is None
    ):
        return FALLBACK_PLANNER
    return chosen


def plan(
    problem: PlanningProblem,
    *,
    figure: Figure,
    planner: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float, str], None] | None = None,
    engine: str | None = None,
) -> PlanResult:
    """Plan `problem`; the keyword arguments override its `[plan]` table's values. `should_stop` is
    polled while solving (True: stop, and return the best path found so far); `progress(fraction,
    message)` hears how far the time limit has run; `engine` (default: the scenario's): "cpp" (the
    system's OMPL in C++), the Python wheel with the propagator "native" (compiled C) or "python", or
    "auto" (cpp when it works, else native when a C compiler works). Raises PlanError (OMPL missing, a
    planner this OMPL cannot build, an engine that is unavailable, a wrong keyword argument)."""
    from . import cpp_engine
    from . import solve as solving
    from .independent_check import check
    from .propagator import StatePropagator
    from .request import PLAN_ENGINES

    model = problem.model
    table = problem.table
    engine = table.engine if engine is None else engine
    if engine not in PLAN_ENGINES:
        raise PlanError(f"unknown engine `{engine}`; choose one of {', '.join(PLAN_ENGINES)}")
    in_cpp, fallback = cpp_engine.choose(engine)  # PlanError when "cpp" cannot work
    if not in_cpp:
        solving.ompl()
    their_planner = table.planner or default_planner(problem, in_cpp)  # the default: the scenario chose none
    planner = their_planner if planner is None else planner
    if planner not in PLANNERS:
        raise PlanError(f"unknown planner `{planner}`; choose one of {', '.join(PLANNERS)}")
    real = isinstance(time_limit, numbers.Real) and not isinstance(time_limit, bool)
    if time_limit is not None and not (real and math.isfinite(time_limit) and time_limit > 0):
        raise PlanError(f"the time limit must be a number of seconds > 0, not {time_limit!r:.40}")
    if time_limit is not None and time_limit > MAX_TIME_LIMIT:
        raise PlanError(f"the time limit must be at most a day ({MAX_TIME_LIMIT:g} s), not {time_limit:g}")
    limit = table.time_limit if time_limit is None else float(time_limit)  # the scenario's is checked
    whole = isinstance(seed, numbers.Integral) and not isinstance(seed, bool)
    if seed is not None and not (whole and 0 <= seed <= MAX_SEED):
        raise PlanError(f"the seed must be a whole number from 0 to {MAX_SEED}, not {seed!r:.40}")
    chosen_seed = table.seed if seed is None else int(seed)
    note = None if chosen_seed is None or in_cpp else solving.seed(chosen_seed)
    try:
        stepper = StatePropagator(problem, "native" if in_cpp else engine, margin=solving.MARGIN)
    except RuntimeError as e:
        raise PlanError(str(e)) from None
    stopped = [False]

    def stop() -> bool:
        if should_stop is not None and should_stop():
            stopped[0] = True
        return stopped[0]

    began = time.monotonic()
    if in_cpp:
        strict = planner == their_planner  # a goal bias it cannot take: an error, else (another planner) a note
        solution = cpp_engine.solve(problem, stepper, planner, limit, stop, progress, strict, chosen_seed)
    else:
        solution = solving.solve(problem, stepper, planner, limit, stop, progress, strict_bias=planner == their_planner)
    verdict = check(problem, solution.controls, solution.states, stepper.substeps, full=stepper.full)

    def heard(message: str) -> None:
        if progress is not None:
            progress(min(1.0, (time.monotonic() - began) / limit), message)

    # The pipeline is bounded by its work (counted shortcut tries, IPOPT's iterations, two starts), so
    # that a seeded plan repeats; the clock is only its safety, generous enough that a loaded machine
    # does not reach it (at load 10 a 3 s limit cut the shortcut and IPOPT short: plans differed).
    safety = max(PHASE_SAFETY * limit, MIN_PHASE_SAFETY)
    best, verdict, phase, phases = _pipeline(problem, stepper, solution, verdict, safety, stop, chosen_seed, heard)
    propagations = stepper.count
    full = best.full or [list(problem.start)]
    times = timing.step_times(best.controls, table.step) if best.controls else [0.0]
    return PlanResult(
        model_name=model.name,
        planner=planner,
        status=solution.status,
        exact=solution.exact,
        check=verdict,
        time=time.monotonic() - began,
        propagations=propagations,
        tree_size=solution.tree_size,
        path_length=_length(problem, full),
        goal_distance=solution.goal_distance if phase == "planner" else problem.goal_distance(full[-1]),
        engine=stepper.engine,
        seed=chosen_seed if note is None else None,
        note="; ".join(n for n in (note, solution.note, fallback) if n) or None,
        stopped=stopped[0],
        config_names=problem.config_names,
        action_names=problem.action_names,
        times=times,
        path=full,
        controls=[(dict(zip(problem.action_names, v, strict=True)), d) for v, d in best.controls],
        drawing=_drawing(problem, figure, stepper, solution.tree, full),
        cost=best.cost,
        objective=dict(table.objective),
        phases=phases,
        phase=phase,
        solved_by="planner" if phases[0].verified else ("optimize" if phase == "optimize" and verdict.passed else None),
    )


def near_miss(problem: PlanningProblem, solution: Solution) -> bool:
    """Whether the planner's plan is an approximate one ending within NEAR_MISS goal tolerances."""
    return (
        solution.found
        and not solution.exact
        and bool(solution.controls)
        and solution.goal_distance <= NEAR_MISS * problem.table.tolerance
    )


def _pipeline(
    problem: PlanningProblem,
    stepper: StatePropagator,
    solution: Solution,
    verdict: Check,
    safety: float,
    stop: Callable[[], bool],
    seed: int | None,
    heard: Callable[[str], None],
) -> tuple[Candidate, Check, str, list[Phase]]:
    """The pipeline after the planner's first solution, bounded by its work, each phase by `safety`
    seconds of the clock at most: shortcut it, then optimize it (`dcml.planning.shooting`); each
    phase's plan is kept only when it is cheaper and passes the independent check. A near miss (an
    approximate plan within NEAR_MISS tolerances of the goal) skips the shortcut, which keeps the
    plan's end, and goes to the optimizer, whose verified plan is kept whatever its cost. Returns the
    best plan (the planner's when none is verified or better), its check, the phase that made it,
    and every phase."""
    from .independent_check import check
    from .shortcut import TRIES, Candidate, objective_cost, shortcut

    objective = problem.table.objective
    price = objective_cost(problem, objective)
    full = [stepper.full(z) for z in solution.states]
    first = Candidate(solution.controls, solution.states, full, price(solution.controls, full) if full else math.nan)
    verified = solution.exact and verdict.passed
    phases = [Phase("planner", first.cost, verified, solution.time)]
    best, best_check, phase = first, verdict, "planner"
    if not problem.table.optimize:
        return best, best_check, phase, phases
    near = not verified and near_miss(problem, solution)
    why = None if verified else "skipped: the planner's plan is not verified"
    if near:
        why = f"skipped: a near miss ({solution.goal_distance:.3g} from the goal) goes to the optimizer"
    why = "skipped: stopped" if stop() else why
    if why is None:
        heard("shortcutting")
        began = time.monotonic()
        tries = TRIES_BEFORE_OPTIMIZING if importlib.util.find_spec("casadi") is not None else TRIES
        found = shortcut(problem, stepper, first, price, tries=tries, budget=safety, seed=seed or 0, should_stop=stop)
        note = None
        if found is not first:
            judged = check(problem, found.controls, found.states, stepper.substeps, full=stepper.full)
            if judged.passed:
                best, best_check, phase = found, judged, "shortcut"
            else:
                note = f"its plan failed the check ({judged.first_problem}); the planner's is kept"
        else:
            note = "no change made the plan cheaper"
        phases.append(Phase("shortcut", best.cost, True, time.monotonic() - began, note))
    else:
        phases.append(Phase("shortcut", best.cost, verified, 0.0, why))
    if near and not stop():
        why = None
    why = why or ("skipped: stopped" if stop() else None)
    if why is None:
        from .shooting import optimize

        heard("optimizing (CasADi, IPOPT)" + (": closing a near miss" if near else ""))
        began = time.monotonic()

        def verify(plan: Candidate) -> Check:
            return check(problem, plan.controls, plan.states, stepper.substeps, full=stepper.full)

        deadline = time.process_time() + safety  # the optimizer's safety is processor time, as the shortcut's
        found, note = optimize(problem, stepper, best, price, verify, deadline=deadline, should_stop=stop)
        if found is not None:
            if near:  # the first verified plan: any cost beats missing the goal
                (best, best_check), phase = found, "optimize"
                verified, note = True, f"{note}; closed the planner's near miss"
            elif found[0].cost >= best.cost:
                note = f"{note}; no cheaper than the {phase}'s plan, which is kept"
            else:
                (best, best_check), phase = found, "optimize"
        elif note is None or not note.startswith("skipped"):
            note = f"no verified plan: {note}; the {phase}'s is kept"
        phases.append(Phase("optimize", best.cost, verified, time.monotonic() - began, note))
    else:
        phases.append(Phase("optimize", best.cost, verified, 0.0, why))
    return best, best_check, phase, phases


def _length(problem: PlanningProblem, full: list[list[float]]) -> float:
    """Along the path's steps in the plane; a periodic plane coordinate's step across its seam
    counts as the short move it is, not the jump by its period."""
    return cost.length(full, problem.plane, problem.difference)


def _drawing(
    problem: PlanningProblem, figure: Figure, stepper: StatePropagator, tree: list, full: list
) -> dict[str, Any]:
    """What the plot needs besides the path, as plain data."""
    plane = problem.plane or problem.points[0]  # the binder refuses bodies without the plot's plane
    ix, iy = plane
    edges = []
    stride = max(1, -(-len(tree) // MAX_TREE_EDGES))  # every stride-th edge: the tree's shape, drawn in time
    for a, b in tree[::stride]:
        fa, fb = stepper.full(a), stepper.full(b)
        edges.append(((fa[ix], fa[iy]), (fb[ix], fb[iy])))
    from . import footprint

    names = problem.config_names
    bounds = dict(zip(problem.differential, problem.state_bounds, strict=True))
    area = next(((*bounds[a], *bounds[b]) for a, b in [plane, *problem.points] if a in bounds and b in bounds), None)
    return {
        "area": area,
        "plane": (names[ix], names[iy]),
        "heading": None if problem.heading is None else names[problem.heading],
        "points": [(names[a], names[b]) for a, b in problem.points],
        "radius": problem.table.robot_radius,
        "obstacles": [(o.kind, o.data) for o in problem.table.obstacles],
        "goal": {names[i]: v for i, v in problem.goal},
        "tolerance": problem.table.tolerance,
        "constraints": [(c.text, c.low, c.high) for c, _ in problem.constraints],
        "constraint_values": [[value(y) for y in full] for _, value in problem.constraints],
        "tree": edges,
        "periodic": [n for n, p in zip(names, problem.periodic, strict=True) if p],
        "title": figure.title,
        "size": figure.size,
        "dpi": figure.dpi,
        "arrows": figure.arrows,
        **footprint.drawing(problem, full),
    }
