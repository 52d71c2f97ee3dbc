"""A scenario bound to its model through the core's binder (`dcml.language.values`): the names
checked (with a suggestion for a misspelt one), the parameters filled from the defaults and within
their limits, every other value required, the algebraic configurations computed (a given one must
agree) by walking the model's equations — no code is generated — and the action expressions
parsed. The result, a `Setup`, is what `simulate` takes; `bind_start` is what a command without
actions or an end time (`dcml plan`) binds."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

from ..language import values
from ..language.model import Model
from ..simulation.actions import Actions, ActionSpec
from .schema import PlotOptions, Scenario, ScenarioError, Setup, ordinal, show_number


def bind_simulation(scenario: Scenario, model: Model, *, plotting: bool = False) -> Setup:
    """Check the scenario against `model` (a checked `dcml.Model`) and give every value by name.

    `plotting`: a plot will be drawn, so its default configurations must exist."""
    if scenario.t_end is None:
        raise scenario.fail(
            "simulation.t_end", "missing", "give the end time in s: [simulation] t_end = 10 (or --t 10)"
        )
    params = _bind_params(scenario, model)
    x0, given_algebraic = _bind_initial(scenario, model)
    plan = _bind_actions(scenario, model, scenario.t_end)
    plot = _bind_plot(scenario, model, plotting)
    actions = _parse_actions(scenario, model, plan)
    algebraic = _algebraic(scenario, model, params, x0, given_algebraic, actions)
    if scenario.on_limit != "ignore":
        _check_start_limits(scenario, model, {**x0, **algebraic})
    return Setup(
        params=params,
        x0=x0,
        algebraic=algebraic,
        actions=actions,
        t_end=scenario.t_end,
        dt=scenario.dt,
        method=scenario.method,
        engine=scenario.engine,
        rtol=scenario.rtol,
        atol=scenario.atol,
        plot=plot,
        on_limit=scenario.on_limit,
        dense=scenario.dense,
    )


def _check_start_limits(scenario: Scenario, model: Model, start: dict[str, float]) -> None:
    """Every configuration with limits (not periodic: its range is a wrap) starts inside them."""
    try:
        values.check_start(model, start, computed=[n for n in start if n not in scenario.initial])
    except values.ValuesError as e:
        raise scenario.fail(
            f"initial.{e.name}" if e.name in scenario.initial else "initial", e.problem, e.fix
        ) from None


def bind_start(scenario: Scenario, model: Model) -> tuple[dict[str, float], dict[str, float], dict[str, float]]:
    """The parameters, the differential start and the algebraic start (computed; a given one must
    agree): what a command without actions or an end time (`dcml plan`) binds."""
    params = _bind_params(scenario, model)
    x0, given_algebraic = _bind_initial(scenario, model)
    return params, x0, _algebraic(scenario, model, params, x0, given_algebraic)


_TABLE_OF = {"parameter": "params", "configuration": "initial", "action": "actions"}


def _worded(scenario: Scenario, key: str, error: values.ValuesError) -> ScenarioError:
    """The core binder's error at the scenario's `key`, its fix in the scenario's words."""
    fix = error.fix
    if error.reason == "unknown" and error.actually is not None:
        fix = f"move it to [{_TABLE_OF[error.actually]}]"
    elif error.reason == "missing" and error.kind == "parameter":
        fix = f"give its value: [params] {error.name} = … (or -p {error.name}=…)"
    elif error.reason == "missing":
        fix = f"give it: [initial] {error.name} = 0 (or --x0 {error.name}=0)"
    return scenario.fail(key, error.problem, fix)


def _unknown(scenario: Scenario, model: Model, key: str, name: str, kind: str, names: list[str]) -> ScenarioError:
    return _worded(scenario, key, values.unknown(model, name, kind, names))


def _bind_params(scenario: Scenario, model: Model) -> dict[str, float]:
    try:
        return values.parameters(model, scenario.params)
    except values.ValuesError as e:
        raise _worded(scenario, f"params.{e.name}", e) from None


def _bind_initial(scenario: Scenario, model: Model) -> tuple[dict[str, float], dict[str, float]]:
    try:
        return values.start(model, scenario.initial)
    except values.ValuesError as e:
        raise _worded(scenario, f"initial.{e.name}", e) from None


def _bind_actions(scenario: Scenario, model: Model, t_end: float) -> ActionSpec:
    """The actions as `simulate` takes them: {name: value} or [(until, {name: value}), …]."""
    names = [a.name for a in model.actions]
    for name in scenario.actions:
        if name not in names:
            raise _unknown(scenario, model, f"actions.{name}", name, "action", names)
    for i, segment in enumerate(scenario.schedule):
        for name in segment.values:
            if name not in names:
                raise _unknown(scenario, model, f"actions.schedule[{i}].{name}", name, "action", names)

    def checked(key: str, name: str, value: float | str) -> float | str:
        try:
            return values.check_action(model, name, value)
        except values.ValuesError as e:
            raise _worded(scenario, key, e) from None

    if not scenario.schedule:
        for name in names:
            if name not in scenario.actions:
                raise scenario.fail(
                    f"actions.{name}",
                    "missing: every action needs a value",
                    f'give it: [actions] {name} = 0 or "sin(t)" (or -u {name}=0)',
                )
        return {n: checked(f"actions.{n}", n, scenario.actions[n]) for n in names}
    pieces = []
    for i, segment in enumerate(scenario.schedule):
        row = {}
        for name in names:
            if name in segment.values:
                row[name] = checked(f"actions.schedule[{i}].{name}", name, segment.values[name])
            elif name in scenario.actions:
                row[name] = checked(f"actions.{name}", name, scenario.actions[name])
            else:
                raise scenario.fail(
                    f"actions.schedule[{i}].{name}",
                    f"missing (the {ordinal(i + 1)} [[actions.schedule]]): every action needs a value in every entry",
                    f"give it in that entry, or once for every entry under [actions]: {name} = 0",
                )
        pieces.append((math.inf if segment.until is None else segment.until, row))  # t_end may be earlier
    last = scenario.schedule[-1].until
    if last is not None and last < t_end:
        n = len(scenario.schedule) - 1
        raise scenario.fail(
            f"actions.schedule[{n}].until",
            f"the schedule ends at {show_number(last)} s, before t_end = {show_number(t_end)} s",
            "extend it, or leave `until` out of the last entry (it then holds to the end)",
        )
    return pieces


def _bind_plot(scenario: Scenario, model: Model, plotting: bool) -> PlotOptions:
    """The names to plot: those the scenario gives (which must exist), else `x`, `y` and `theta`
    when the model has them. Without both axes there is no path panel, which is an error only when
    the scenario named one axis and a plot is drawn."""
    configs = [c.name for c in model.configs]
    plot = dataclasses.replace(scenario.plot)
    named = [axis for axis in ("x", "y") if getattr(plot, axis) is not None]
    for axis in named:
        if getattr(plot, axis) not in configs:
            raise _unknown(scenario, model, f"plot.{axis}", getattr(plot, axis), "configuration", configs)
    for axis in ("x", "y"):
        if getattr(plot, axis) is None and axis in configs:
            setattr(plot, axis, axis)
    if (plot.x is None) != (plot.y is None):
        missing = "x" if plot.x is None else "y"
        if plotting and named:
            raise scenario.fail(
                f"plot.{missing}",
                f"{model.name} has no configuration `{missing}`",
                f'name the one to plot against plot.{named[0]}: [plot] {missing} = "…"',
            )
        plot.x = plot.y = None
    if plot.heading is None:
        plot.heading = "theta" if "theta" in configs else None
    elif plot.heading is False:
        plot.heading = None
    elif plot.heading not in configs:
        raise _unknown(scenario, model, "plot.heading", str(plot.heading), "configuration", configs)
    return plot


def _algebraic(
    scenario: Scenario,
    model: Model,
    params: dict[str, float],
    x0: dict[str, float],
    given: dict[str, float],
    actions: Actions | None = None,
) -> dict[str, float]:
    """The algebraic configurations at the start, computed with the actions at t = 0 (`actions`, an
    `Actions`; none: zeros); a given one must agree (`values.check_agreement`)."""
    if not model.algebraic_configs:
        return {}
    state = [float(x0.get(c.name, 0.0)) for c in model.configs]
    p = tuple(params[d.name] for d in model.params)

    def project(y: Sequence[float], u: list[float]) -> list[float]:
        return project_start(model, params, y, u)

    u0 = [0.0] * len(model.actions)
    if actions is not None:
        u0 = actions.values(actions.segment_at(0.0), 0.0, state, p, project)
    projected = project(state, u0)
    computed = {c.name: float(projected[model.state_index(c.name)]) for c in model.algebraic_configs}
    for name, value in given.items():
        try:
            values.check_agreement(model, name, value, computed[name])
        except values.ValuesError as e:
            raise scenario.fail(f"initial.{name}", e.problem, e.fix) from None
    return computed


def project_start(model: Model, params: dict[str, float], y: Sequence[float], u: Sequence[float]) -> list[float]:
    """`y` projected as every target's `project` does (the periodic differential configurations
    wrapped, the algebraic ones computed from them, then wrapped where periodic), by walking the
    model's equations in their computation order: binding a scenario generates no code."""
    from ..simulation import exprs  # the language's constants are its own

    configs = model.configs
    bounds = model.config_bounds
    algebraic = {c.name for c in model.algebraic_configs}
    y = [
        _wrap(float(v), *bounds[i]) if c.periodic and c.name not in algebraic else float(v)
        for i, (c, v) in enumerate(zip(configs, y, strict=True))
    ]
    known: dict[str, float] = {c.name: c.value for c in model.constants if c.value is not None}
    known.update(params)
    known.update({a.name: float(v) for a, v in zip(model.actions, u, strict=True)})
    known.update({c.name: v for c, v in zip(configs, y, strict=True)})
    for equation in model.order:
        if equation.derivative or equation.expr is None:
            continue
        try:
            known[equation.target] = exprs.evaluate(equation.expr, known)
        except exprs.ExpressionError:
            known[equation.target] = math.nan
    out = [known[c.name] if c.name in algebraic else y[i] for i, c in enumerate(configs)]
    return [_wrap(v, *bounds[i]) if c.periodic else v for i, (c, v) in enumerate(zip(configs, out, strict=True))]


def _wrap(value: float, lower: float, upper: float) -> float:
    """`value` wrapped into [lower, upper) by the one formula of every target (`symbolic.functions.wrap`)."""
    period = upper - lower
    return lower + math.fmod(math.fmod(value - lower, period) + period, period)


def _parse_actions(scenario: Scenario, model: Model, plan: ActionSpec) -> Actions:
    """The engine's Actions, parsed from `plan` (so a bad expression is refused before the run),
    each expression checked alone so that the error names its key."""
    from ..simulation.simulation_error import SimulationError

    names = [a.name for a in model.actions]
    for key, name, text in _expressions(plan):
        try:
            Actions.parse(model, {n: (text if n == name else 0.0) for n in names})
        except SimulationError as e:
            reason = e.message.removeprefix(f"actions: `{name}` = ")
            fix = "" if "write" in reason else "write a DCML expression of t, the configurations and the parameters"
            raise scenario.fail(key, reason, fix) from None
    try:
        return Actions.parse(model, plan)
    except SimulationError as e:  # one that needs the whole schedule (an algebraic loop, say)
        raise scenario.fail("actions", e.message, "") from None


def _expressions(plan: ActionSpec) -> list[tuple[str, str, str]]:
    """(key, action, text) of every expression in the specification, keyed as in the scenario."""
    found = []
    if isinstance(plan, dict):
        found = [(f"actions.{n}", n, v) for n, v in plan.items() if isinstance(v, str)]
    else:
        for i, (_, row) in enumerate(plan):
            found += [(f"actions.schedule[{i}].{n}", n, v) for n, v in row.items() if isinstance(v, str)]
    return found
