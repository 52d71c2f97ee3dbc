"""Which equation a bad value comes from: the model's equations are evaluated one by one, in the
order their inputs are computed (variables, algebraic configurations, derivatives), by walking
their syntax trees, and the first whose value is not finite is named. When every equation is
finite but f is not (an algebraic configuration's rate, by the chain rule, at a singular point),
the configuration whose rate is not finite is named; when the integrator gave up with every value
finite, the derivative growing fastest."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..language.builtins import CONSTANTS
from ..language.syntax import Equation
from . import exprs
from .inputs import SimulationInputs, actions_at
from .simulation_error import SimulationError, describe_state


def _values(problem: SimulationInputs, y, u) -> dict[str, float]:
    model = problem.model
    values: dict[str, float] = {name: c.value for name, c in CONSTANTS.items()}
    values.update({c.name: c.value for c in model.constants if c.value is not None})
    values.update({p.name: v for p, v in zip(model.params, problem.numeric.params, strict=True)})
    values.update({a.name: float(v) for a, v in zip(model.actions, u, strict=True)})
    values.update({c.name: float(v) for c, v in zip(model.configs, y, strict=True)})
    return values


def first_nonfinite_equation(problem: SimulationInputs, y, u) -> tuple[Equation, float] | None:
    """The first equation (in computation order) whose value is NaN or infinite, and that value."""
    values = _values(problem, y, u)
    for equation in problem.model.order:
        if equation.expr is None:
            continue
        try:
            value = exprs.evaluate(equation.expr, values)
        except exprs.ExpressionError:
            continue
        if not math.isfinite(value):
            return equation, value
        if not equation.derivative:
            values[equation.target] = value
    return None


def _label(problem: SimulationInputs, row: int) -> str:
    name = problem.config_names[row]
    return name if row in problem.numeric.algebraic else f"d({name})"


def nonfinite_action(problem: SimulationInputs, t: float, u, where: str) -> str | None:
    """ "the action `v` = `0/0` is nan at t=… (…): …" for the first action whose value at t is not
    finite (its expression named), or None."""
    from .actions import Expression

    acts = problem.actions
    for i, (name, value) in enumerate(zip(acts.names, u, strict=True)):
        if not math.isfinite(value):
            given = acts.segments[acts.segment_at(t)].values[i]
            text = f" = `{given.text}`" if isinstance(given, Expression) else ""
            return (
                f"the action `{name}`{text} is {value} {where}, not a finite number: the model is not at fault;"
                " change the action's expression"
            )
    return None


@dataclass(frozen=True)
class Diagnosis:
    """Why a run stopped at `time` (in `state`), as data: `cause` is "action" (an action's value is
    not finite: its expression's fault, not the model's), "equation" (an equation's value is not
    finite), "rate" (a configuration's rate is not, every equation being finite) or "integrator"
    (the integrator gave up with every value finite); `text` says it, without the engine's name."""

    cause: str
    text: str
    equation: str | None
    time: float
    state: dict[str, float]

    def error(self, engine: str) -> SimulationError:
        return SimulationError(f"{engine}: {self.text}", equation=self.equation, time=self.time, state=self.state)


def bad_value(problem: SimulationInputs, engine: str, t: float, y, reason: str, u=None) -> SimulationError:
    """The SimulationError for a run stopped at time t in raw state y (differential entries as
    integrated): `reason` is "nonfinite" (f gave NaN or inf) or the integrator's own message."""
    return diagnose(problem, t, y, reason, u).error(engine)


def diagnose(problem: SimulationInputs, t: float, y, reason: str, u=None) -> Diagnosis:
    """Why a run stopped at time t in raw state y (see `bad_value`)."""
    import numpy as np

    numeric = problem.numeric
    y = np.asarray(y, dtype=float)
    if u is None:
        u = actions_at(problem, t, y)
    with np.errstate(all="ignore"):
        state_y = numeric.project(y, u)
        f = numeric.f(state_y, np.asarray(u, dtype=float))
    state = problem.state(state_y)
    where = f"at t={t:.9g} ({describe_state(state)})"
    action = nonfinite_action(problem, t, u, where)
    if action is not None:  # before the equations: a NaN action makes every equation reading it NaN
        return Diagnosis("action", action, None, t, state)
    found = first_nonfinite_equation(problem, state_y, u)
    if found is not None:
        equation, value = found
        text = (
            f"the equation `{equation.label}` gives {value} {where}; the model is singular there,"
            " or the state left its valid range"
        )
        return Diagnosis("equation", text, equation.label, t, state)
    bad_rows = [i for i in range(numeric.n) if not math.isfinite(f[i])]
    if bad_rows:
        label = _label(problem, bad_rows[0])
        text = (
            f"the rate of `{problem.config_names[bad_rows[0]]}` (equation `{label}`) is {f[bad_rows[0]]}"
            f" {where}; the model is singular there"
        )
        return Diagnosis("rate", text, label, t, state)
    differential = problem.differential
    row = max(differential, key=lambda i: abs(f[i])) if differential else 0
    why = "f is not finite" if reason == "nonfinite" else reason.rstrip(".")
    text = (
        f"the integrator gave up ({why}) {where}; `{_label(problem, row)}` grows fastest"
        f" ({f[row]:.6g}): the solution may blow up there"
    )
    return Diagnosis("integrator", text, _label(problem, row), t, state)
