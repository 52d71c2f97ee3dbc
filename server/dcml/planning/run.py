"""`plan_scenario`: read a scenario, check it against its model, plan with OMPL, check the plan by
simulating it again, and give a `PlanResult`."""

from __future__ import annotations

import itertools
import math
import numbers
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .. import scenario as scenarios  # until `plan` takes a bound problem (issue 21, step 4)
from ..scenario.plan_table import MAX_SEED, MAX_TIME_LIMIT, PLANNERS
from .errors import PlanError
from .result import PlanResult


def load(
    scenario_path: str | os.PathLike[str],
    model_name: str | None = None,
    shown: str | None = None,
) -> tuple[scenarios.Scenario, Any]:
    """The scenario and its model (ScenarioError for a mistake in either, or an unreadable file)."""
    import dcml

    try:
        scenario = scenarios.read(scenario_path, shown)
    except OSError as e:
        raise scenarios.ScenarioError(str(scenario_path), None, f"cannot read it: {e.strerror or e}") from None
    if model_name is not None:
        scenario = scenarios.override(scenario, model_name=model_name)
    path = scenarios.locate_model(scenario)
    document = dcml.load(path)
    errors = [d for d in document.diagnostics if d.is_error]
    if errors:
        first = errors[0]
        raise scenarios.ScenarioError(
            f"{path}:{first.span.line + 1}:{first.span.column + 1}",
            None,
            first.message,
            "fix the model first (dcml check)",
        )
    return scenario, scenarios.choose_model(scenario, list(document.models), str(path))


def plan_scenario(
    scenario_path: str | os.PathLike[str],
    *,
    model_name: str | None = None,
    planner: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float, str], None] | None = None,
    engine: str = "auto",
) -> PlanResult:
    """Plan the scenario at `scenario_path` (a TOML file with a `[plan]` table); the keyword
    arguments override the scenario's values. `should_stop` is polled while solving (True: stop,
    and return the best path found so far); `progress(fraction, message)` hears how far the time
    limit has run; `engine`: the propagator, "native" (compiled C), "python" or "auto" (native when
    a C compiler works). Raises ScenarioError (a mistake in the scenario, named by key), PlanError
    (OMPL missing, a planner this OMPL cannot build, a propagator that is unavailable)."""
    from .solve import ompl

    if not isinstance(scenario_path, str | os.PathLike):
        raise PlanError(f"scenario_path must be the path of a scenario file (TOML), not {scenario_path!r:.40}")
    if model_name is not None and not isinstance(model_name, str):
        raise PlanError(f"model_name must be a model's name (text), not {model_name!r:.40}")
    ompl()  # OMPL missing: say so before any work
    scenario, model = load(scenario_path, model_name)
    return plan(
        scenario,
        model,
        planner=planner,
        time_limit=time_limit,
        seed=seed,
        should_stop=should_stop,
        progress=progress,
        engine=engine,
    )


def plan(
    scenario: scenarios.Scenario,
    model: Any,
    *,
    planner: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float, str], None] | None = None,
    engine: str = "auto",
) -> PlanResult:
    """Plan a scenario already read, for its model (see `plan_scenario`)."""
    from ..scenario.plan import bind_plan
    from . import solve as solving
    from .check import check
    from .propagator import ENGINES, Stepper

    solving.ompl()
    problem = bind_plan(scenario, model)
    table = problem.table
    planner = table.planner if planner is None else planner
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
    note = None if chosen_seed is None else solving.seed(chosen_seed)
    if engine not in ENGINES:
        raise PlanError(f"unknown propagator engine `{engine}`; choose one of {', '.join(ENGINES)}")
    try:
        stepper = Stepper(problem, engine, margin=solving.MARGIN)
    except RuntimeError as e:
        raise PlanError(str(e)) from None
    stopped = [False]

    def stop() -> bool:
        if should_stop is not None and should_stop():
            stopped[0] = True
        return stopped[0]

    solution = solving.solve(problem, stepper, planner, limit, stop, progress, strict_bias=planner == table.planner)
    propagations = stepper.count
    verdict = check(problem, solution.controls, solution.states, stepper.substeps, full=stepper.full)
    full = [stepper.full(z) for z in solution.states] or [list(problem.start)]
    times = [k * table.step for k in range(len(full))]
    return PlanResult(
        model_name=model.name,
        planner=planner,
        status=solution.status,
        exact=solution.exact,
        check=verdict,
        time=solution.time,
        propagations=propagations,
        tree_size=solution.tree_size,
        path_length=_length(problem, full),
        goal_distance=solution.goal_distance,
        engine=stepper.engine,
        seed=chosen_seed if note is None else None,
        note="; ".join(n for n in (note, solution.note) if n) or None,
        stopped=stopped[0],
        config_names=problem.config_names,
        action_names=problem.action_names,
        times=times,
        path=full,
        controls=[(dict(zip(problem.action_names, v, strict=True)), d) for v, d in solution.controls],
        drawing=_drawing(problem, scenario, stepper, solution.tree, full),
    )


def _length(problem: Any, full: list[list[float]]) -> float:
    """Along the path's steps in the plane; a periodic plane coordinate's step across its seam
    counts as the short move it is, not the jump by its period."""
    if problem.plane is None:
        return math.nan
    ix, iy = problem.plane
    diff = problem.difference
    return sum(math.hypot(diff(ix, a[ix], b[ix]), diff(iy, a[iy], b[iy])) for a, b in itertools.pairwise(full))


def _drawing(problem: Any, scenario: scenarios.Scenario, stepper: Any, tree: list, full: list) -> dict[str, Any]:
    """What the plot needs besides the path, as plain data."""
    plane = problem.plane or problem.points[0]
    ix, iy = plane
    edges = []
    for a, b in tree:
        fa, fb = stepper.full(a), stepper.full(b)
        edges.append(((fa[ix], fa[iy]), (fb[ix], fb[iy])))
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
        "title": scenario.plot.title,
        "size": scenario.plot.size,
        "dpi": scenario.plot.dpi,
        "arrows": scenario.plot.arrows,
        "source": str(Path(scenario.source)),
    }
