"""The `[uncertainty]` table of a scenario (docs/scenarios.md): read and checked for shape (no model
needed) by `read`, which `dcml.scenario.read` calls (its `EXTENSIONS`), and bound to a model by
`bind` — names resolved, nominal values and limits attached. Every mistake is named by its dotted
key (`uncertainty.params.r.normal`) with a fix, like the rest of the schema.

    [uncertainty]
    runs = 1000            # Monte Carlo runs
    seed = 1               # the draws are reproducible
    delay = 2              # control delay, in the law's steps
    [uncertainty.params]   # about the scenario's values
    r = { normal = 0.03, relative = true }      # standard deviation 3 % of the nominal
    L = { uniform = [0.155, 0.165] }            # values, uniform in the interval
    [uncertainty.initial]  # about the reference's start (differential configurations)
    theta = { normal = 0.02 }
    [uncertainty.noise]    # actuation noise: a standard deviation added to each action, every step
    u_l = 0.1
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from ..control.uncertainty import KINDS, MIN_INSIDE, Bound, Spread, Uncertainty, UncertaintyRequest
from ..planning.planners import MAX_SEED
from .plan_table import MAX_COORDINATE

if TYPE_CHECKING:
    from ..language.model import Model
    from .schema import Scenario, ScenarioChecks

KEYS = ("runs", "seed", "delay", "params", "initial", "noise")
SPREAD_KEYS = (*KINDS, "relative")
#: Runs of one study: each is a row of every array of the batch (10^6 × 300 steps of BART's 9
#: configurations are 22 GB of states if kept; the statistics keep far less).
MAX_RUNS = 1_000_000
#: A control delay longer than this many steps is a mistake, not a robot.
MAX_DELAY = 100_000


def read(table: Mapping[str, Any], context: ScenarioChecks) -> UncertaintyRequest:
    """The reader `scenario.loads` calls with the `[uncertainty]` table and its `ScenarioChecks`."""
    context.keys(table, "uncertainty", KEYS)
    found: dict[str, Any] = {}
    if "runs" in table:
        found["runs"] = context.integer(table["runs"], "uncertainty.runs", 1, MAX_RUNS, "runs = 1000")
    if "seed" in table:
        found["seed"] = context.integer(table["seed"], "uncertainty.seed", 0, MAX_SEED, "seed = 1")
    if "delay" in table:
        found["delay"] = context.integer(table["delay"], "uncertainty.delay", 0, MAX_DELAY, "delay = 2  (steps)")
    for name, example in (
        ("params", "r = { normal = 0.03, relative = true }"),
        ("initial", "theta = { normal = 0.02 }"),
    ):
        if name in table:
            entries = _table(context, table[name], f"uncertainty.{name}", example)
            found[name] = {k: _spread(context, v, f"uncertainty.{name}.{k}", k) for k, v in entries.items()}
    if "noise" in table:
        example = "v = 0.05  (the standard deviation added to the action, in its unit)"
        entries = _table(context, table["noise"], "uncertainty.noise", example)
        found["noise"] = {k: _std(context, v, f"uncertainty.noise.{k}", f"{k} = 0.05") for k, v in entries.items()}
    return UncertaintyRequest(**found)


def _table(context: ScenarioChecks, value: Any, key: str, example: str) -> Mapping[str, Any]:
    if not isinstance(value, dict):
        raise context.fail(key, "must be a table", f"write it as a [{key}] header with e.g. {example}")
    return value


def _std(context: ScenarioChecks, value: Any, key: str, example: str) -> float:
    number = context.number(value, key, example)
    if not 0 <= number <= MAX_COORDINATE:
        raise context.fail(key, f"a standard deviation lies in [0, {MAX_COORDINATE:g}], not {number:g}", example)
    return number


def _spread(context: ScenarioChecks, value: Any, key: str, name: str) -> Spread:
    example = f"{name} = {{ normal = 0.03, relative = true }} (or {{ uniform = [0.97, 1.03], relative = true }})"
    if not isinstance(value, dict):
        raise context.fail(key, "must be a distribution, not a single number", f"write e.g. {example}")
    context.keys(value, key, SPREAD_KEYS)
    kinds = [k for k in KINDS if k in value]
    if len(kinds) != 1:
        raise context.fail(key, "must give exactly one distribution: normal or uniform", f"write e.g. {example}")
    relative = value.get("relative", False)
    if not isinstance(relative, bool):
        raise context.fail(f"{key}.relative", "must be true or false", "write relative = true (a share of the nominal)")
    kind = kinds[0]
    where = f"{key}.{kind}"
    if kind == "normal":
        return Spread(kind, (_std(context, value[kind], where, f"{name} = {{ normal = 0.03 }}"),), relative, key)
    items = value[kind]
    uniform = f"{name} = {{ uniform = [0.97, 1.03], relative = true }}"
    if not isinstance(items, list) or len(items) != 2:
        raise context.fail(where, "must be [low, high]", f"write e.g. {uniform}")
    low, high = (_number(context, v, f"{where}[{j}]", uniform) for j, v in enumerate(items))
    if not low < high:
        raise context.fail(where, f"the low end {low:g} is not below the high end {high:g}", f"write e.g. {uniform}")
    return Spread(kind, (low, high), relative, key)


def _number(context: ScenarioChecks, value: Any, key: str, example: str) -> float:
    number = context.number(value, key, example)
    if not abs(number) <= MAX_COORDINATE:
        raise context.fail(key, f"{number:g} is out of range (within ±{MAX_COORDINATE:g})", f"write e.g. {example}")
    return number


# -- against a model --------------------------------------------------------------------------------
def bind(scenario: Scenario, model: Model) -> Uncertainty:
    """The scenario's `[uncertainty]` (an empty one when it has none) checked against `model`:
    every name one of its parameters, differential configurations or actions, every spread able to
    fall inside its value's limits; ScenarioError names the key of a mistake."""
    from .bind import bind_start

    request = scenario.tables.get("uncertainty") or UncertaintyRequest()
    params, x0, _ = bind_start(scenario, model)
    param_names = [p.name for p in model.params]
    configs = [c.name for c in model.configs]
    differential = {c.name for c in model.differential_configs}
    actions = [a.name for a in model.actions]
    bound_params = []
    for name, spread in request.params.items():
        if name not in param_names:
            raise _unknown(scenario, spread.key, name, "parameter", param_names)
        decl = model.params[param_names.index(name)]
        low, high = decl.range if decl.range is not None else (-float("inf"), float("inf"))
        bound_params.append(_bound(scenario, spread, param_names.index(name), params[name], low, high, 0.0))
    bound_initial = []
    for name, spread in request.initial.items():
        if name not in configs:
            raise _unknown(scenario, spread.key, name, "configuration", configs)
        if name not in differential:
            raise scenario.fail(
                spread.key,
                f"`{name}` is computed from the other configurations of {model.name} (it is algebraic)",
                "give the spread to the differential configurations it is computed from",
            )
        i = configs.index(name)
        low, high = model.config_bounds[i]
        period = high - low if model.configs[i].periodic else 0.0
        bound_initial.append(_bound(scenario, spread, i, x0[name], low, high, period))
    noise = [0.0] * len(actions)
    for name, std in request.noise.items():
        if name not in actions:
            raise _unknown(scenario, f"uncertainty.noise.{name}", name, "action", actions)
        noise[actions.index(name)] = std
    return Uncertainty(
        request.runs, request.seed, request.delay, tuple(params.values()), tuple(bound_params),
        tuple(bound_initial), tuple(noise),
    )  # fmt: skip


def _bound(
    scenario: Scenario, spread: Spread, index: int, nominal: float, low: float, high: float, period: float
) -> Bound:
    if spread.relative and nominal == 0:
        raise scenario.fail(
            f"{spread.key}.relative",
            "a share of the nominal value 0 is no spread",
            "give the spread in the value's unit (leave out relative = true)",
        )
    if not period:
        share = spread.inside_share(nominal, low, high)
        if share < MIN_INSIDE:
            what = (
                f"uniform over [{spread.interval(nominal)[0]:g}, {spread.interval(nominal)[1]:g}]"  # type: ignore[index]
                if spread.kind == "uniform"
                else f"normal about {nominal:g} (standard deviation {spread.std(nominal):g})"
            )
            raise scenario.fail(
                spread.key,
                f"draws {what} fall inside the limits [{low:g}, {high:g}] {share:.2%} of the time"
                " (draws outside are redrawn)",
                "spread the value inside its limits (or change the limits in the model)",
            )
    return Bound(index, spread, nominal, low, high, period)


def _unknown(scenario: Scenario, key: str, name: str, kind: str, names: list[str]):
    from ..language.suggest import closest

    suggestion = closest(name, names)
    listed = ", ".join(names) or "none"
    fix = f"did you mean `{suggestion}`? " if suggestion else ""
    return scenario.fail(key, f"unknown {kind} `{name}` (the model's {kind}s: {listed})", f"{fix}use one of them")
