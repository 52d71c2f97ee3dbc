"""The `[track]` table of a scenario: read and checked for shape (no model needed), every mistake named
by its dotted key (`track.Q.theta`) and a fix, like the rest of the schema; `check_names` then checks
its names against the model. Read by `dcml.scenario.read` (its `EXTENSIONS`); only the control layer's
plain data (`dcml.control.track_request`) is imported here.

    [track]
    reference = "plan"         # or "schedule": the [actions] simulated (default: plan when there is a [plan])
    dt = 0.1                   # the control step [s] (default: the plan's step, or [simulation] dt)
    substeps = 4               # the model's RK4 steps per control step
    t_end = 40                 # the closed loop's end [s], at or past the reference's (default: its end)
    settle = 5                 # or: how long the loop runs on after the reference's end [s]
    engine = "auto"            # native (the law in C), numpy, or auto
    offset = { x = 0.1 }       # the closed loop's start: the reference's, moved by these
    Q = { x = 10, y = 10 }     # weights by name over Bryson's defaults (1/span² of the limits)
    R = { v = 1 }
    Q_f = { x = 100 }          # the final state's (default: Q)
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from ..control.track_request import DT_RANGE, LOOP_ENGINES, MAX_SUBSTEPS, MAX_VALUE, SOURCES, TrackRequest
from ..language.suggest import closest

if TYPE_CHECKING:
    from ..language.model import Model
    from .schema import Scenario, ScenarioChecks

KEYS = ("reference", "dt", "substeps", "t_end", "settle", "engine", "offset", "Q", "R", "Q_f")
#: table → (what its names are, an example)
NAMED = {
    "offset": ("configuration", "offset = { x = 0.1 }"),
    "Q": ("configuration", "Q = { x = 10 }"),
    "R": ("action", "R = { v = 1 }"),
    "Q_f": ("configuration", "Q_f = { x = 100 }"),
}


def read(table: Mapping[str, Any], context: ScenarioChecks) -> TrackRequest:
    """The reader `scenario.loads` calls with the `[track]` table and its `ScenarioChecks`."""
    context.keys(table, "track", KEYS)
    values: dict[str, Any] = {}
    if "reference" in table:
        values["reference"] = context.choice(table["reference"], "track.reference", SOURCES)
    if "dt" in table:
        dt = context.positive(table["dt"], "track.dt", "dt = 0.1")
        low, high = DT_RANGE
        if not low <= dt <= high:
            raise context.fail(
                "track.dt",
                f"{dt:g} s is outside [{low:g}, {high:g}] s, the control steps a law takes",
                "write e.g. dt = 0.1",
            )
        values["dt"] = dt
    if "substeps" in table:
        values["substeps"] = context.integer(table["substeps"], "track.substeps", 1, MAX_SUBSTEPS, "substeps = 4")
    if "t_end" in table:
        t_end = context.positive(table["t_end"], "track.t_end", "t_end = 30")
        if t_end > MAX_VALUE:
            raise context.fail("track.t_end", f"{t_end:g} s is too long a run", "write e.g. t_end = 30")
        values["t_end"] = t_end
    if "settle" in table:
        if "t_end" in table:
            raise context.fail(
                "track.settle", "is given with t_end: they both say when the loop ends", "keep one of them"
            )
        settle = context.number(table["settle"], "track.settle", "settle = 5")
        if not 0 <= settle <= MAX_VALUE:
            raise context.fail("track.settle", f"must be 0 or more, not {settle:g}", "write e.g. settle = 5")
        values["settle"] = settle
    if "engine" in table:
        values["engine"] = context.choice(table["engine"], "track.engine", LOOP_ENGINES)
    for name, (_, example) in NAMED.items():
        if name in table:
            values[name] = _named(
                context, table[name], f"track.{name}", example, zero=name != "R", sign=name == "offset"
            )
    return TrackRequest(**values)


def _named(context: ScenarioChecks, value: Any, key: str, example: str, zero: bool, sign: bool) -> dict[str, float]:
    """A table name = number: an offset (any sign), or a weight (≥ 0, or > 0 when not `zero`)."""
    if not isinstance(value, dict):
        raise context.fail(key, "must be a table of name = number", f"write e.g. {example}")
    found = {}
    for name, item in value.items():
        where = f"{key}.{name}"
        number = context.number(item, where, example)
        if abs(number) > MAX_VALUE:
            raise context.fail(
                where, f"{number:g} is out of range: it lies within ±{MAX_VALUE:g}", f"write e.g. {example}"
            )
        if not sign and (number < 0 or (number == 0 and not zero)):
            bound = "0 or more" if zero else "greater than 0"
            raise context.fail(where, f"a weight must be {bound}, not {number:g}", f"write e.g. {example}")
        found[name] = number
    return found


def check_names(scenario: Scenario, request: TrackRequest, model: Model) -> None:
    """Every name of the table is the model's (a weight's of the right kind; an offset's a differential
    configuration: an algebraic one is computed from them). ScenarioError naming the key otherwise."""
    configs = [c.name for c in model.configs]
    differential = [c.name for c in model.differential_configs]
    actions = [a.name for a in model.actions]
    for table, (kind, _) in NAMED.items():
        names = actions if kind == "action" else configs
        for name in getattr(request, table):
            key = f"track.{table}.{name}"
            if name not in names:
                other = "an action" if name in actions else "a configuration" if name in configs else None
                if other is not None:
                    problem = f"`{name}` is {other}, not {'an action' if kind == 'action' else 'a configuration'}"
                    fix = "weigh configurations in Q and Q_f, actions in R"
                else:
                    problem = f"`{model.name}` has no {kind} `{name}`"
                    suggestion = closest(name, names)
                    listed = f"its {kind}s: {', '.join(names) or 'none'}"
                    fix = f"did you mean `{suggestion}`? {listed}" if suggestion else listed
                raise scenario.fail(key, problem, fix)
            if table == "offset" and name not in differential:
                raise scenario.fail(
                    key,
                    f"`{name}` is an algebraic configuration, computed from the others",
                    f"offset the differential ones ({', '.join(differential)})",
                )
