"""A scenario's `[plan]` table bound to its model: every name resolved to an index, every bound
finite, the start valid and the goal clear of the obstacles — all before OMPL is touched. The
result is the planning layer's `PlanningProblem`; the parameters and the start are bound as for a
simulation (`bind.bind_start`, through the core's binder)."""

from __future__ import annotations

import math
from collections.abc import Callable

from ..language import values
from ..language.model import Model
from ..language.suggest import closest
from ..planning import footprint, geometry
from ..planning.planning_problem import Configuration, PlanningProblem, resolver
from ..planning.request import DEFAULTS, Constraint, PlanRequest
from .bind import bind_start
from .plan_table import MAX_COORDINATE
from .schema import Scenario, ScenarioError


def bind_plan(scenario: Scenario, model: Model) -> PlanningProblem:
    """Check the scenario's `[plan]` table against `model`; ScenarioError names the key of a mistake."""
    table = scenario.tables.get("plan")
    if table is None:
        raise scenario.fail(
            "plan", "missing: planning needs a [plan] table", "add one with at least a goal: [plan.goal] x = 2, y = 1"
        )
    if not table.goal:
        raise scenario.fail("plan.goal", "missing", "say where to go: [plan.goal] x = 2, y = 1, tolerance = 0.2")
    params, x0, algebraic = bind_start(scenario, model)
    names = tuple(c.name for c in model.configs)
    actions = tuple(a.name for a in model.actions)
    periodic = tuple(c.periodic for c in model.configs)
    for key, given, known, kind in (
        ("plan.goal", table.goal, names, "configuration"),
        ("plan.bounds", table.bounds, names, "configuration"),
        ("plan.actions", table.actions, actions, "action"),
        ("plan.action_rates", table.action_rates, actions, "action"),
    ):
        for name in given:
            if name not in known:
                raise _unknown(scenario, f"{key}.{name}", name, kind, model)
    differential = tuple(names.index(c.name) for c in model.differential_configs)
    start = [0.0] * len(names)
    for name, value in {**x0, **algebraic}.items():
        start[names.index(name)] = value
    model_bounds = model.config_bounds
    state_bounds = []
    for i in differential:
        low, high = table.bounds.get(names[i], model_bounds[i])
        if not (math.isfinite(low) and math.isfinite(high)):
            raise scenario.fail(
                f"plan.bounds.{names[i]}",
                f"missing: `{names[i]}` has no limits in {model.name}, and a planner samples within limits",
                f"give them: [plan.bounds] {names[i]} = [-1, 5]",
            )
        _within(scenario, f"plan.bounds.{names[i]}", names[i], low, high, model.name)
        if not low <= start[i] <= high:
            raise scenario.fail(
                f"initial.{names[i]}",
                f"{start[i]:g} is outside the planning bounds [{low:g}, {high:g}] of `{names[i]}`",
                "start inside them, or widen them under [plan.bounds]",
            )
        state_bounds.append((low, high))
    checked = tuple(
        (names.index(c.name), *table.bounds.get(c.name, model_bounds[names.index(c.name)]))
        for c in model.algebraic_configs
        if c.name in table.bounds or any(map(math.isfinite, model_bounds[names.index(c.name)]))
    )
    control_bounds = []
    for name, (low, high) in zip(actions, model.action_bounds, strict=True):
        if name in table.actions:
            given_low, given_high = table.actions[name]
            if given_low < low or given_high > high:
                raise scenario.fail(
                    f"plan.actions.{name}",
                    f"[{given_low:g}, {given_high:g}] is outside `{name}`'s limits [{low:g}, {high:g}] in the model",
                    "give limits inside the model's (or change the model)",
                )
            low, high = given_low, given_high
        if not (math.isfinite(low) and math.isfinite(high)):
            raise scenario.fail(
                f"plan.actions.{name}",
                f"missing: the action `{name}` has no limits in {model.name}, and a planner samples within limits",
                f"give them: [plan.actions] {name} = [-1, 1] (or `{name} in [-1, 1]` in the model)",
            )
        _within(scenario, f"plan.actions.{name}", name, low, high, model.name)
        control_bounds.append((low, high))
    _goal_region(scenario, table, names, periodic, dict(zip(differential, state_bounds, strict=True)))
    points = () if table.bodies and table.robot_points is None else _points(scenario, table, names, model)
    problem = PlanningProblem(
        model=model,
        table=table,
        params=params,
        config_names=names,
        action_names=actions,
        differential=differential,
        periodic=periodic,
        start=tuple(start),
        state_bounds=tuple(state_bounds),
        checked_bounds=checked,
        control_bounds=tuple(control_bounds),
        goal=tuple((names.index(n), v) for n, v in table.goal.items()),
        points=points,
        plane=_plane(scenario, names),
        heading=_heading(scenario, names),
        constraints=_constraints(scenario, table, names, params),
        bodies=_bodies(scenario, table, names, params, model),
        workspace=table.workspace,
        goal_tolerances=_goal_tolerances(scenario, table, model, dict(zip(differential, state_bounds, strict=True))),
        weights=_weights(scenario, table, names, differential, model),
    )
    _check_places(scenario, problem)
    _check_bodies_at_goal(scenario, problem)
    _objective(scenario, problem)
    return problem


def _objective(scenario: Scenario, problem: PlanningProblem) -> None:
    """A length needs the plane it is measured in (the plot's x and y)."""
    if problem.table.objective.get("length") and problem.plane is None:
        raise scenario.fail(
            "plan.objective",
            "weighs the length in the plane, but the model has no configurations `x`, `y` (nor [plot] x and y)",
            "name the plane under [plot] (x = ..., y = ...), or choose time or effort",
        )


def _within(scenario: Scenario, key: str, name: str, low: float, high: float, model: str) -> None:
    """Limits taken from the model (the scenario gave none) within ±MAX_COORDINATE, as a scenario's are."""
    if max(abs(low), abs(high)) > MAX_COORDINATE:
        table, _, entry = key.partition(".")[2].partition(".")
        raise scenario.fail(
            key,
            f"`{name}`'s limits [{low:g}, {high:g}] in {model} reach beyond ±{MAX_COORDINATE:g}, a plan's range",
            f"give narrower ones: [plan.{table}] {entry} = [-1, 5]",
        )


def _goal_region(
    scenario: Scenario, table: PlanRequest, names, periodic, bounds: dict[int, tuple[float, float]]
) -> None:
    """The goal's tolerance smaller than the planning region across the goal's plain configurations
    (when they all have planning bounds): one as large lets every state reach the goal, and
    `tolerance = 1e308` reported "reaches the goal: yes" at a distance of 4.5e306."""
    plain = [names.index(n) for n in table.goal if not periodic[names.index(n)] and n not in table.goal_tolerances]
    if not plain and table.tolerance != DEFAULTS["tolerance"]:
        if not table.goal_tolerances:
            angles = ", ".join(table.goal)
            raise scenario.fail(
                "plan.goal.tolerance",
                f"the goal names angles only ({angles}), whose region heading_tolerance gives: tolerance"
                " would only scale the distance reported (1e9 reported one of 4.46e+07 for a reached goal)",
                "leave tolerance out, and give heading_tolerance",
            )
        raise scenario.fail(
            "plan.goal.tolerance",
            "every configuration of the goal has a tolerance of its own or is an angle: tolerance would only"
            " scale the distance reported",
            "leave tolerance out",
        )
    if not plain or not all(i in bounds for i in plain):
        return
    across = math.hypot(*(bounds[i][1] - bounds[i][0] for i in plain))
    if table.tolerance >= across:
        region = ", ".join(names[i] for i in plain)
        raise scenario.fail(
            "plan.goal.tolerance",
            f"{table.tolerance:g} is not smaller than the planning region itself ({across:.4g} across {region}):"
            " every state would reach the goal",
            f"give a tolerance smaller than {across:.4g}, e.g. tolerance = {_round_down(across / 20)}",
        )


def _goal_tolerances(
    scenario: Scenario, table: PlanRequest, model: Model, bounds: dict[int, tuple[float, float]]
) -> tuple[tuple[int, float], ...]:
    """(index, tolerance) of the goal's configurations with a tolerance of their own, each smaller than
    what it bounds: half an angle's period, an interval's planning span (else every state is within)."""
    names = tuple(c.name for c in model.configs)
    found = []
    for name, tolerance in table.goal_tolerances.items():
        i = names.index(name)
        periodic = model.configs[i].periodic
        low, high = model.config_bounds[i] if periodic else bounds.get(i, (-math.inf, math.inf))
        across = (high - low) / 2 if periodic else high - low
        if tolerance >= across:
            what = "half the period" if periodic else "the planning bounds' span"
            raise scenario.fail(
                f"plan.goal.{name}.tolerance",
                f"{tolerance:g} is not smaller than {what} of `{name}` ({across:.4g}): every state would be within it",
                f"give a tolerance smaller than {across:.4g}, e.g. tolerance = {_round_down(across / 20)}",
            )
        found.append((i, tolerance))
    return tuple(found)


def _weights(
    scenario: Scenario, table: PlanRequest, names: tuple[str, ...], differential: tuple[int, ...], model: Model
) -> tuple[tuple[int, float], ...]:
    """(index, weight) of `[plan.weights]`, each a configuration of the planner's state space."""
    found = []
    for name, weight in table.weights.items():
        key = f"plan.weights.{name}"
        if name not in names:
            raise _unknown(scenario, key, name, "configuration", model)
        if names.index(name) not in differential:
            raise scenario.fail(
                key,
                f"`{name}` is computed from the other configurations (algebraic), so it has no place in the"
                " planner's state space to weigh",
                "weigh the configurations it is computed from, or leave it out",
            )
        found.append((names.index(name), weight))
    return tuple(found)


def _round_down(value: float) -> str:
    """A short number no larger than `value` (for an example)."""
    return f"{float(f'{value:.1g}'):g}"


def _unknown(scenario: Scenario, key: str, name: str, kind: str, model: Model) -> ScenarioError:
    """A name the model does not have as a `kind`, in the plan's words: a goal or a bound names a
    configuration whatever else the name is (the core binder's "is an action" fix is for [params]
    and [initial])."""
    known = values.names_of(model, kind)
    suggestion = closest(name, known)
    fix = f"did you mean `{suggestion}`?" if suggestion else f"use one of {model.name}'s {kind}s"
    listed = ", ".join(known) or "none"
    return scenario.fail(key, f"unknown {kind} `{name}` of {model.name} (its {kind}s: {listed})", fix)


def _points(
    scenario: Scenario, table: PlanRequest, names: tuple[str, ...], model: Model
) -> tuple[tuple[int, int], ...]:
    if table.robot_points is None:
        pair = (scenario.plot.x or "x", scenario.plot.y or "y")
        if not all(n in names for n in pair):
            raise scenario.fail(
                "plan.robot_points",
                f"missing: {model.name} has no configurations `{pair[0]}` and `{pair[1]}` to place the robot in"
                " the plane",
                'name them: robot_points = [["x_front", "y_front"]]',
            )
        return ((names.index(pair[0]), names.index(pair[1])),)
    found = []
    for i, pair in enumerate(table.robot_points):
        for name in pair:
            if name not in names:
                raise _unknown(scenario, f"plan.robot_points[{i}]", name, "configuration", model)
        found.append((names.index(pair[0]), names.index(pair[1])))
    return tuple(found)


def _plane(scenario: Scenario, names: tuple[str, ...]) -> tuple[int, int] | None:
    x, y = scenario.plot.x or "x", scenario.plot.y or "y"
    return (names.index(x), names.index(y)) if x in names and y in names else None


def _heading(scenario: Scenario, names: tuple[str, ...]) -> int | None:
    heading = scenario.plot.heading
    if heading is False:
        return None
    name = "theta" if heading is None else heading
    return names.index(name) if name in names else None


def _constraints(
    scenario: Scenario, table: PlanRequest, names: tuple[str, ...], params: dict[str, float]
) -> tuple[tuple[Constraint, Callable[[Configuration], float]], ...]:
    found = []
    fix = "write a DCML expression of the configurations and the parameters"
    for constraint in table.constraints:
        evaluate = _expression(scenario, f"{constraint.key}.expr", constraint.text, names, params, fix)
        found.append((constraint, lambda y, evaluate=evaluate: evaluate(0.0, y, ())))
    return tuple(found)


def _check_places(scenario: Scenario, problem: PlanningProblem) -> None:
    """The start valid; the goal inside the bounds and clear of every obstacle."""
    why = problem.valid(problem.start)
    if why is not None:
        raise scenario.fail(
            "initial", f"the start is not allowed: {why}", "move the start, or the obstacle or constraint"
        )
    goal = dict(problem.goal)
    bounds = dict(zip(problem.differential, problem.state_bounds, strict=True))
    for i, value in goal.items():
        low, high = bounds.get(i, (-math.inf, math.inf))
        if not problem.periodic[i] and not low <= value <= high:
            name = problem.config_names[i]
            raise scenario.fail(
                f"plan.goal.{name}",
                f"{value:g} is outside the planning bounds [{low:g}, {high:g}] of `{name}`",
                "move the goal inside them, or widen them under [plan.bounds]",
            )
    pairs = [*problem.points] + ([problem.plane] if problem.plane else [])
    radius = problem.table.robot_radius
    for ix, iy in pairs:
        if ix in goal and iy in goal:
            gx, gy = goal[ix], goal[iy]
            for k in problem.obstacle_index.near([(gx, gy)], radius):  # every one it touches, in order
                obstacle = problem.table.obstacles[k]
                if geometry.distance(obstacle.kind, obstacle.data, gx, gy) <= radius:
                    nx, ny = problem.config_names[ix], problem.config_names[iy]
                    raise scenario.fail(
                        "plan.goal",
                        f"the goal ({nx} = {gx:g}, {ny} = {gy:g}) lies inside {obstacle.key}"
                        + (f" or within the robot's radius {radius:g} of it" if radius else ""),
                        "move the goal, or the obstacle",
                    )


def _bodies(
    scenario: Scenario, table: PlanRequest, names: tuple[str, ...], params: dict[str, float], model: Model
) -> tuple[footprint.BoundBody, ...]:
    """Each body's pose expressions parsed and checked against the model's configurations, parameters
    and constants (as the constraints are), the plot's x, y and heading where none is given."""
    found = []
    heading = _heading(scenario, names)
    defaults = {"x": scenario.plot.x or "x", "y": scenario.plot.y or "y"}
    if table.bodies and table.robot_points is None and _plane(scenario, names) is None:
        raise scenario.fail(
            "plan.bodies",
            f"{model.name} has no configurations `{defaults['x']}` and `{defaults['y']}` to draw the plan in the plane",
            "name them: [plot] x = …, y = … (or give robot_points)",
        )
    for body in table.bodies:
        texts, evaluators = [], []
        for part, text in (("x", body.x), ("y", body.y), ("heading", body.heading)):
            key = f"{body.key}.{part}"
            if text is None and part == "heading":
                text = "0" if heading is None else names[heading]
            elif text is None:
                if defaults[part] not in names:
                    raise scenario.fail(
                        key,
                        f"missing: {model.name} has no configuration `{defaults[part]}` to place the body at",
                        f'give its {part} as an expression, e.g. {part} = "{names[0] if names else part}"',
                    )
                text = defaults[part]
            texts.append(text)
            fix = "write a DCML expression of the configurations and the parameters, e.g. x - L1*cos(theta1)"
            evaluators.append(_expression(scenario, key, text, names, params, fix))
        ex, ey, eh = evaluators

        def pose(y: Configuration, ex=ex, ey=ey, eh=eh) -> tuple[float, float, float]:
            return ex(0.0, y, ()), ey(0.0, y, ()), eh(0.0, y, ())

        found.append(footprint.BoundBody(body, tuple(texts), pose))  # type: ignore[arg-type]
    return tuple(found)


def _expression(scenario: Scenario, key: str, text: str, names: tuple[str, ...], params: dict[str, float], fix: str):
    """A constraint's or a body pose's expression as an evaluator of (t, y, u), or ScenarioError at
    `key` naming the closest name (`fix` when none is close)."""
    from ..language.builtins import CONSTANTS
    from ..simulation import exprs

    try:
        tree = exprs.parse(text)
        used = exprs.names(tree)
    except exprs.ExpressionError as e:
        raise scenario.fail(key, str(e), fix) from None
    for name in used:
        if name not in names and name not in params and name not in CONSTANTS:
            suggestion = closest(name, [*names, *params])
            raise scenario.fail(
                key,
                f"`{text}` reads `{name}`, which is no configuration or parameter",
                f"did you mean `{suggestion}`?" if suggestion else fix,
            )
    try:
        return exprs.evaluator(tree, resolver(names, params))
    except exprs.ExpressionError as e:
        raise scenario.fail(key, str(e), fix) from None


def _check_bodies_at_goal(scenario: Scenario, problem: PlanningProblem) -> None:
    """A goal that places a body wholly (its pose reads only configurations the goal gives, and
    parameters) puts it clear of the obstacles and inside the workspace."""
    from ..simulation import exprs

    goal = dict(problem.goal)
    y = list(problem.start)
    for i, value in goal.items():
        y[i] = value
    given = {problem.config_names[i] for i in goal}
    configurations = set(problem.config_names)
    for body in problem.bodies:
        read = {n for text in body.texts for n in exprs.names(exprs.parse(text))} & configurations
        if not read <= given:
            continue
        kind, shape, (qx, qy, qr) = footprint.placed(body, body.pose(y))
        if problem.workspace is not None and not geometry.inside_box(kind, shape, problem.workspace) >= 0:
            raise scenario.fail(
                "plan.goal",
                f"at the goal {body.body.key} reaches outside the workspace {list(problem.workspace)}",
                "move the goal, or widen plan.workspace",
            )
        for k in problem.obstacle_index.near([(qx, qy)], qr):
            obstacle = problem.table.obstacles[k]
            if geometry.shapes(kind, shape, obstacle.kind, obstacle.data) <= 0:
                raise scenario.fail(
                    "plan.goal",
                    f"at the goal {body.body.key} touches {obstacle.key}",
                    "move the goal, or the obstacle",
                )
