"""The `[plan]` table of a scenario: read and checked for shape (no model needed), with every
mistake named by its dotted key (`plan.obstacles[2].circle`) and a fix, like the rest of the schema.

Read by `dcml.scenario.read` (its `EXTENSIONS`); only the standard library and the planning layer's
plain data are imported here: the accepted options (`dcml.planning.planners`) and what a plan is
asked, `dcml.planning.request.PlanRequest`, which the reader builds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from typing import TYPE_CHECKING, Any

from ..planning.planners import MAX_SEED, MAX_TIME_LIMIT, PLANNERS
from ..planning.request import OBJECTIVES, PLAN_ENGINES, Body, Constraint, Obstacle, PlanRequest

if TYPE_CHECKING:
    from .schema import ScenarioChecks

KEYS = (
    "planner",
    "time_limit",
    "step",
    "control_duration",
    "goal_bias",
    "seed",
    "robot_radius",
    "robot_points",
    "goal",
    "bounds",
    "actions",
    "obstacles",
    "constraints",
    "bodies",
    "workspace",
    "weights",
    "objective",
    "optimize",
    "action_rates",
    "engine",
)
GOAL_KEYS = ("tolerance", "heading_tolerance")  # besides the names of configurations
OWN_GOAL_KEYS = ("value", "tolerance")  # of a configuration's goal with its own tolerance
SHAPES = ("circle", "box", "polygon")
CONSTRAINT_KEYS = ("expr", "min", "max")
BODY_KEYS = ("x", "y", "heading")  # besides its one shape
#: A robot's parts are judged one by one at every check: a few dozen at most.
MAX_BODIES = 64
#: A body's polygon: its corners are tested against each near obstacle's edges.
MAX_BODY_CORNERS = 256
#: Every length and coordinate of a plan (bounds, goal, obstacles, radius, tolerance) lies within
#: ±MAX_COORDINATE: there a double still resolves 1.2e-7, a thousandth of the clearance the planner
#: keeps (solve.MARGIN); far beyond, squared distances overflow (plan bounds of ±1e308 made OMPL
#: refuse its own state space, a robot_radius of 1e308 overflowed the collision test).
MAX_COORDINATE = 1e9
#: The propagation step: OMPL silently replaces a step below 2.2e-16 s with one of its own (the
#: check then counted 1e300 steps of the scenario's); a microsecond is far below any robot's.
STEP_RANGE = (1e-6, 1e3)
#: Obstacles are data of the planner's checker (arrays and a grid: a check costs about the same with
#: 10 or 100,000); what grows with their number is reading them: on a loaded 2-core machine 100,000
#: circles took 8 s to read (TOML) and about 140 MB, 200,000 polygon corners 3 s and about 110 MB.
#: More are refused, so that a scenario's memory and reading time stay bounded.
MAX_OBSTACLES = 100_000
MAX_CORNERS = 200_000
#: Each constraint is C code in the planner's checker (built once per model and constraint text): 2,000
#: built and planned in 18 s.
MAX_CONSTRAINTS = 2_000


def read(table: Mapping[str, Any], context: ScenarioChecks) -> PlanRequest:
    """The reader `scenario.loads` calls with the `[plan]` table and its `ScenarioChecks`."""
    context.keys(table, "plan", KEYS)
    values: dict[str, Any] = {}
    if "planner" in table:
        values["planner"] = context.choice(table["planner"], "plan.planner", PLANNERS)
    if "time_limit" in table:
        limit = context.positive(table["time_limit"], "plan.time_limit", "time_limit = 5")
        if limit > MAX_TIME_LIMIT:
            raise context.fail(
                "plan.time_limit",
                f"{limit:g} s is longer than a day ({MAX_TIME_LIMIT:g} s)",
                "write e.g. time_limit = 5",
            )
        values["time_limit"] = limit
    if "step" in table:
        step = context.positive(table["step"], "plan.step", "step = 0.1")
        low, high = STEP_RANGE
        if not low <= step <= high:
            raise context.fail(
                "plan.step",
                f"{step:g} s is outside [{low:g}, {high:g}] s, the propagation steps a plan takes",
                "write e.g. step = 0.1",
            )
        values["step"] = step
    if "control_duration" in table:
        values["control_duration"] = _duration(context, table["control_duration"])
    if "goal_bias" in table:
        bias = context.number(table["goal_bias"], "plan.goal_bias", "goal_bias = 0.05")
        if not 0 <= bias <= 1:
            raise context.fail("plan.goal_bias", f"must lie in [0, 1], not {bias:g}", "write e.g. goal_bias = 0.05")
        values["goal_bias"] = bias
    if "seed" in table:
        values["seed"] = context.integer(table["seed"], "plan.seed", 0, MAX_SEED, "seed = 1")
    if "robot_radius" in table:
        radius = _coordinate(context, table["robot_radius"], "plan.robot_radius", "robot_radius = 0.2")
        if radius < 0:
            raise context.fail(
                "plan.robot_radius", f"must be 0 or more, not {radius:g}", "write e.g. robot_radius = 0.2"
            )
        values["robot_radius"] = radius
    if "robot_points" in table:
        values["robot_points"] = _points(context, table["robot_points"])
    if "goal" in table:
        values.update(_goal(context, table["goal"]))
    if "bounds" in table:
        values["bounds"] = _intervals(context, table["bounds"], "plan.bounds", "x_front = [-1, 6]", _coordinate)
    if "actions" in table:
        values["actions"] = _intervals(context, table["actions"], "plan.actions", "u_l = [-5, 5]", _coordinate)
    if "obstacles" in table:
        values["obstacles"] = tuple(_obstacles(context, table["obstacles"]))
    if "constraints" in table:
        values["constraints"] = tuple(_constraints(context, table["constraints"]))
    values.update(_bodies_and_workspace(context, table))
    if "weights" in table:
        values["weights"] = _weights(context, table["weights"])
    values.update(_optimization(context, table))
    values.update(_engine(context, table))
    return PlanRequest(**values)


def _engine(context: ScenarioChecks, table: Mapping[str, Any]) -> dict[str, str]:
    """`engine`: who plans (auto, cpp, native, python), when given."""
    return {"engine": context.choice(table["engine"], "plan.engine", PLAN_ENGINES)} if "engine" in table else {}


def _table(context: ScenarioChecks, value: Any, key: str, example: str) -> Mapping[str, Any]:
    if not isinstance(value, dict):
        raise context.fail(key, "must be a table", f"write it as a [{key}] header with e.g. {example}")
    return value


def _array(context: ScenarioChecks, value: Any, key: str, example: str) -> list[Any]:
    if not isinstance(value, list):
        raise context.fail(key, "must be an array", f"write e.g. {example}")
    return value


def _duration(context: ScenarioChecks, value: Any) -> tuple[int, int]:
    key, example = "plan.control_duration", "control_duration = [1, 10]"
    items = _array(context, value, key, example)
    if len(items) != 2:
        raise context.fail(key, f"needs two integers (min, max), not {len(items)} values", f"write e.g. {example}")
    low = context.integer(items[0], f"{key}[0]", 1, 1_000_000, example)
    high = context.integer(items[1], f"{key}[1]", 1, 1_000_000, example)
    if low > high:
        raise context.fail(key, f"the minimum {low} is larger than the maximum {high}", f"write e.g. {example}")
    return low, high


def _points(context: ScenarioChecks, value: Any) -> tuple[tuple[str, str], ...]:
    key, example = "plan.robot_points", 'robot_points = [["x_front", "y_front"], ["x_rear", "y_rear"]]'
    items = _array(context, value, key, example)
    if not items:
        raise context.fail(key, "is empty", f"name at least one pair of configurations: {example}")
    pairs = []
    for i, pair in enumerate(items):
        if not isinstance(pair, list) or len(pair) != 2:
            raise context.fail(f"{key}[{i}]", "must be a pair of configuration names", f"write e.g. {example}")
        pairs.append(tuple(context.string(name, f"{key}[{i}]", example) for name in pair))
    return tuple(pairs)  # type: ignore[return-value]


def _goal(context: ScenarioChecks, value: Any) -> dict[str, Any]:
    goal = _table(context, value, "plan.goal", "x = 4, y = 0, tolerance = 0.2")
    found: dict[str, Any] = {"goal": {}, "goal_tolerances": {}}
    for name, item in goal.items():
        key = f"plan.goal.{name}"
        if name == "heading_tolerance":
            found[name] = context.positive(item, key, f"{name} = 0.3")
            if found[name] > math.pi:
                raise context.fail(
                    key, f"{found[name]:g} is more than π: two headings differ by at most π", f"write e.g. {name} = 0.3"
                )
        elif name in GOAL_KEYS:
            found[name] = context.positive(_coordinate(context, item, key, f"{name} = 0.2"), key, f"{name} = 0.2")
        elif isinstance(item, dict):
            found["goal"][name], found["goal_tolerances"][name] = _own_goal(context, item, key, name)
        else:
            found["goal"][name] = _coordinate(context, item, key, f"{name} = 1.5")
    if not found["goal"]:
        raise context.fail("plan.goal", "names no configuration", "give the goal's values, e.g. x = 4, y = 0")
    return found


def _own_goal(context: ScenarioChecks, item: Mapping[str, Any], key: str, name: str) -> tuple[float, float]:
    """`name = { value = 0, tolerance = 0.05 }`: a configuration's goal within a tolerance of its own."""
    example = f"{name} = {{ value = 0, tolerance = 0.05 }}"
    context.keys(item, key, OWN_GOAL_KEYS)
    for part in OWN_GOAL_KEYS:
        if part not in item:
            raise context.fail(f"{key}.{part}", "missing", f"write {example} (or {name} = 0 for the shared tolerance)")
    value = _coordinate(context, item["value"], f"{key}.value", example)
    where = f"{key}.tolerance"
    return value, context.positive(_coordinate(context, item["tolerance"], where, example), where, example)


def _weights(context: ScenarioChecks, value: Any) -> dict[str, float]:
    """`[plan.weights]` name = a positive number: the configurations' weights in the planner's distance."""
    table = _table(context, value, "plan.weights", "theta = 0.5")
    weights = {}
    for name, item in table.items():
        key = f"plan.weights.{name}"
        weights[name] = context.positive(_coordinate(context, item, key, f"{name} = 0.5"), key, f"{name} = 0.5")
    return weights


def _intervals(
    context: ScenarioChecks,
    value: Any,
    key: str,
    example: str,
    coordinate: Callable[[ScenarioChecks, Any, str, str], float] | None = None,
) -> dict[str, tuple[float, float]]:
    """name = [low, high] of each entry; `coordinate` reads each end (default: a finite number)."""
    coordinate = coordinate or (lambda context, item, where, example: context.number(item, where, example))
    table = _table(context, value, key, example)
    intervals = {}
    for name, item in table.items():
        where = f"{key}.{name}"
        items = _array(context, item, where, example)
        if len(items) != 2:
            raise context.fail(
                where, f"needs two numbers (low, high), not {len(items)} values", f"write e.g. {example}"
            )
        low = coordinate(context, items[0], f"{where}[0]", example)
        high = coordinate(context, items[1], f"{where}[1]", example)
        if not low < high:
            raise context.fail(
                where, f"the low end {low:g} is not below the high end {high:g}", f"write e.g. {example}"
            )
        intervals[name] = (low, high)
    return intervals


def _coordinate(context: ScenarioChecks, value: Any, key: str, example: str) -> float:
    """A finite number within ±MAX_COORDINATE."""
    number = context.number(value, key, example)
    if not abs(number) <= MAX_COORDINATE:
        raise context.fail(
            key,
            f"{number:g} is out of range: a plan's coordinates, lengths and limits lie within ±{MAX_COORDINATE:g}",
            f"write e.g. {example} (in the model's units)",
        )
    return number


def _entries(context: ScenarioChecks, value: Any, key: str, example: str) -> Iterator[tuple[str, Mapping[str, Any]]]:
    """(dotted key, table) of each entry of an array of tables."""
    for i, entry in enumerate(_array(context, value, key, example)):
        if not isinstance(entry, dict):
            raise context.fail(f"{key}[{i}]", "must be a table", f"write each entry as {example}")
        yield f"{key}[{i}]", entry


def _obstacles(context: ScenarioChecks, value: Any) -> list[Obstacle]:
    example = "[[plan.obstacles]] circle = [2, 0.5, 0.3]  (or box = [x0, y0, x1, y1], polygon = [[x, y], …])"
    entries = _array(context, value, "plan.obstacles", example)
    if len(entries) > MAX_OBSTACLES:
        raise context.fail(
            "plan.obstacles",
            f"{len(entries):,} obstacles are more than the {MAX_OBSTACLES:,} a plan takes (each is read into"
            " memory, about 1.4 kB)",
            "merge small obstacles into boxes or polygons, or plan in a smaller area",
        )
    found = []
    corners = 0
    for key, entry in _entries(context, entries, "plan.obstacles", example):
        context.keys(entry, key, SHAPES)
        shapes = [s for s in SHAPES if s in entry]
        if len(shapes) != 1:
            raise context.fail(key, "must give exactly one shape: circle, box or polygon", f"write e.g. {example}")
        kind = shapes[0]
        found.append(Obstacle(kind, _shape(context, kind, entry[kind], f"{key}.{kind}"), key))
        corners += len(found[-1].data) if kind == "polygon" else 0
        if corners > MAX_CORNERS:
            raise context.fail(
                f"{key}.polygon",
                f"the polygons have more than {MAX_CORNERS:,} corners altogether, more than a plan takes",
                "simplify them (fewer corners), or cover them with boxes",
            )
    return found


def _shape(context: ScenarioChecks, kind: str, value: Any, key: str) -> tuple:
    if kind == "polygon":
        example = "polygon = [[0, 0], [1, 0], [0.5, 1]]"
        corners = _array(context, value, key, example)
        if len(corners) < 3:
            raise context.fail(key, f"needs at least 3 corners, not {len(corners)}", f"write e.g. {example}")
        points = []
        for j, corner in enumerate(corners):
            if not isinstance(corner, list) or len(corner) != 2:
                raise context.fail(f"{key}[{j}]", "must be a corner [x, y]", f"write e.g. {example}")
            points.append(tuple(_coordinate(context, c, f"{key}[{j}]", example) for c in corner))
        return tuple(points)
    example = {
        "circle": "circle = [2, 0.5, 0.3]  (centre x, y, radius)",
        "box": "box = [1, -1, 2, -0.2]  (x0, y0, x1, y1)",
    }[kind]
    numbers = _array(context, value, key, example)
    if len(numbers) != (3 if kind == "circle" else 4):
        raise context.fail(
            key, f"needs {3 if kind == 'circle' else 4} numbers, not {len(numbers)}", f"write e.g. {example}"
        )
    data = tuple(_coordinate(context, v, f"{key}[{j}]", example) for j, v in enumerate(numbers))
    if kind == "circle" and data[2] <= 0:
        raise context.fail(key, f"the radius must be greater than 0, not {data[2]:g}", f"write e.g. {example}")
    if kind == "box" and not (data[0] < data[2] and data[1] < data[3]):
        raise context.fail(key, "the first corner must lie below and left of the second", f"write e.g. {example}")
    return data


def _constraints(context: ScenarioChecks, value: Any) -> list[Constraint]:
    example = '[[plan.constraints]] expr = "hypot(x_front - x_rear, y_front - y_rear)", min = 0.45, max = 0.55'
    entries = _array(context, value, "plan.constraints", example)
    if len(entries) > MAX_CONSTRAINTS:
        raise context.fail(
            "plan.constraints",
            f"{len(entries):,} constraints are more than the {MAX_CONSTRAINTS:,} a plan takes (each becomes C code"
            " the planner's library is compiled from)",
            "combine them (min and max of one expression), or keep those that can bind",
        )
    found = []
    for key, entry in _entries(context, entries, "plan.constraints", example):
        context.keys(entry, key, CONSTRAINT_KEYS)
        if "expr" not in entry:
            raise context.fail(f"{key}.expr", "missing", f"give the expression: {example}")
        text = context.string(entry["expr"], f"{key}.expr", 'expr = "hypot(x, y)"')
        if "min" not in entry and "max" not in entry:
            raise context.fail(key, "gives neither min nor max", "bound the expression: min = 0.45, max = 0.55")
        low = context.number(entry["min"], f"{key}.min", "min = 0.45") if "min" in entry else -float("inf")
        high = context.number(entry["max"], f"{key}.max", "max = 0.55") if "max" in entry else float("inf")
        if not low < high:
            raise context.fail(key, f"min {low:g} is not below max {high:g}", "write e.g. min = 0.45, max = 0.55")
        found.append(Constraint(text, low, high, key))
    return found


def _bodies_and_workspace(context: ScenarioChecks, table: Mapping[str, Any]) -> dict[str, Any]:
    """`bodies` and `workspace`, when given."""
    found: dict[str, Any] = {}
    if "bodies" in table:
        found["bodies"] = tuple(_bodies(context, table["bodies"]))
    if "workspace" in table:
        example = "workspace = [-1, -1, 6, 1]  (x0, y0, x1, y1)"
        numbers = _array(context, table["workspace"], "plan.workspace", example)
        if len(numbers) != 4:
            raise context.fail("plan.workspace", f"needs 4 numbers, not {len(numbers)}", f"write e.g. {example}")
        box = tuple(_coordinate(context, v, f"plan.workspace[{j}]", example) for j, v in enumerate(numbers))
        if not (box[0] < box[2] and box[1] < box[3]):
            raise context.fail(
                "plan.workspace", "the first corner must lie below and left of the second", f"write e.g. {example}"
            )
        found["workspace"] = box
    return found


def _bodies(context: ScenarioChecks, value: Any) -> list[Body]:
    example = '[[plan.bodies]] box = [-0.25, -0.125, 0.25, 0.125], x = "x", y = "y", heading = "theta"'
    entries = _array(context, value, "plan.bodies", example)
    if not entries:
        raise context.fail("plan.bodies", "is empty", f"give at least one body: {example}")
    if len(entries) > MAX_BODIES:
        raise context.fail(
            "plan.bodies",
            f"{len(entries):,} bodies are more than the {MAX_BODIES} a plan takes (each is judged at every check)",
            "merge bodies into polygons",
        )
    found = []
    for key, entry in _entries(context, entries, "plan.bodies", example):
        context.keys(entry, key, (*SHAPES, *BODY_KEYS))
        shapes = [s for s in SHAPES if s in entry]
        if len(shapes) != 1:
            raise context.fail(key, "must give exactly one shape: box, polygon or circle", f"write e.g. {example}")
        kind = shapes[0]
        data = _shape(context, kind, entry[kind], f"{key}.{kind}")
        if kind == "polygon" and len(data) > MAX_BODY_CORNERS:
            raise context.fail(
                f"{key}.polygon",
                f"{len(data)} corners are more than the {MAX_BODY_CORNERS} a body takes",
                "simplify it (fewer corners)",
            )
        places = {
            name: context.string(entry[name], f"{key}.{name}", f'{name} = "{name if name != "heading" else "theta"}"')
            for name in BODY_KEYS
            if name in entry
        }
        found.append(Body(kind, data, places.get("x"), places.get("y"), places.get("heading"), key))
    return found


def _optimization(context: ScenarioChecks, table: Mapping[str, Any]) -> dict[str, Any]:
    """`objective` (a term of OBJECTIVES, or a table of their weights), `optimize` (a boolean) and
    `[plan.action_rates]` (action → the largest |du/dt|, > 0), the options of the anytime pipeline."""
    found: dict[str, Any] = {}
    if "objective" in table:
        found["objective"] = _objective(context, table["objective"])
    if "optimize" in table:
        if not isinstance(table["optimize"], bool):
            raise context.fail("plan.optimize", "must be true or false", "write optimize = true (or false)")
        found["optimize"] = table["optimize"]
    if "action_rates" in table:
        example = "v = 1.0  (the largest |dv/dt|, in the action's unit per second)"
        rates = _table(context, table["action_rates"], "plan.action_rates", example)
        found["action_rates"] = {
            name: context.positive(
                _coordinate(context, v, f"plan.action_rates.{name}", example), f"plan.action_rates.{name}", example
            )
            for name, v in rates.items()
        }
    return found


def _objective(context: ScenarioChecks, value: Any) -> dict[str, float]:
    key, example = "plan.objective", 'objective = "time" (or "length", "effort", or { time = 1, effort = 0.1 })'
    if isinstance(value, str):
        return {context.choice(value, key, OBJECTIVES): 1.0}
    if not isinstance(value, dict):
        raise context.fail(key, "must be a string or a table of weights", f"write e.g. {example}")
    context.keys(value, key, OBJECTIVES)
    weights = {}
    for term, weight in value.items():
        w = context.number(weight, f"{key}.{term}", f"{term} = 1")
        if w < 0 or w > MAX_COORDINATE:
            raise context.fail(
                f"{key}.{term}", f"must lie in [0, {MAX_COORDINATE:g}], not {w:g}", f"write e.g. {term} = 1"
            )
        weights[term] = w
    if not any(weights.values()):
        raise context.fail(key, "weighs nothing: every weight is 0 (or none is given)", f"write e.g. {example}")
    return weights
