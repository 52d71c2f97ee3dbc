"""A tracking law as plain numbers, for the `tracking` adapters (`dcml generate --with tracking`):
the reference, the gains and the action limits of `dcml.control.law.TrackingLaw`, which the control
layer turns into this (`dcml.control.law_export`), so that generating code imports no NumPy.

Every target prints the same law (`c_tracking`, `cpp_tracking`, `python_tracking`):

    k = step_at(t) = floor((t - t0) / dt + STEP_SLACK), within [0, N] (0 for NaN)
    e = x - x_ref[min(k, N)]   (a periodic configuration's error wrapped into [-period/2, period/2))
    u = clip(u_ref[j] - K[j] e, u_low, u_high),   j = min(k, N - 1)

(past the reference's end the last step's gain and action hold, with its final state). The wrap is
NumPy's remainder (the divisor's sign), so each target computes what the law's Python does.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .emitter import Unit

#: A time this close below a step's start (in steps) counts as that step: t = k·dt computed in
#: floating point may fall a rounding short of it.
STEP_SLACK = 1e-9


@dataclass(frozen=True)
class LawTable:
    model_name: str
    config_names: tuple[str, ...]
    action_names: tuple[str, ...]
    t0: float
    dt: float
    x_ref: tuple[float, ...]  # (N + 1) × n, row-major
    u_ref: tuple[float, ...]  # N × m
    gains: tuple[float, ...]  # N × m × n
    periods: tuple[float, ...]  # n: 0 where not periodic
    u_low: tuple[float, ...]  # m: -inf where unbounded
    u_high: tuple[float, ...]
    source: str = "a reference"  # what it tracks, for the file's comment

    @property
    def n(self) -> int:
        return len(self.config_names)

    @property
    def m(self) -> int:
        return len(self.action_names)

    @property
    def steps(self) -> int:
        return len(self.u_ref) // max(1, self.m)


def step_at(t0: float, dt: float, steps: int, t: float) -> int:
    """The law's step at time t (see the module) for a reference of `steps` steps of dt from t0: the one
    formula every target prints."""
    s = (t - t0) / dt + STEP_SLACK
    if not s >= 0:  # before t0, or NaN
        return 0
    if s >= steps:
        return steps
    return math.floor(s)


#: The law's tables in the order every target prints them: (the name, the LawTable field, the size in
#: the targets' N, NX and NU).
TABLES = (
    ("X_REF", "x_ref", "(N + 1) * NX"),
    ("U_REF", "u_ref", "N * NU"),
    ("GAINS", "gains", "N * NU * NX"),
    ("PERIOD", "periods", "NX"),
    ("U_LO", "u_low", "NU"),
    ("U_HI", "u_high", "NU"),
)


def tables(law: LawTable, table: Callable[[str, str, tuple[float, ...]], list[str]]) -> list[str]:
    """Every table of the law, in order, each as a target prints it: `table(name, size, values)`."""
    return [line for name, field, size in TABLES for line in table(name, size, getattr(law, field))]


def literals(nan: str, inf: str, minus_inf: str) -> Callable[[float], str]:
    """A target's double literal: one that reads back as the value exactly, and its spellings of NaN and
    the infinities."""

    def literal(value: float) -> str:
        if math.isnan(value):
            return nan
        if math.isinf(value):
            return inf if value > 0 else minus_inf
        return repr(float(value))

    return literal


def describe(
    law: LawTable, *, order: str, limits: str, call: str, indent: str = "  ", spaced: bool = False
) -> list[str]:
    """The generated file's account of the law (the module's formulas with the law's numbers): `order`, where
    the configurations' order is; `limits`, the target's names of the action limits; `call`, how its
    function at time t reads; `spaced`, the formulas set off by blank lines."""
    gap = [""] if spaced else []
    return [
        f"The tracking law of model `{law.model_name}` along {law.source}: {law.steps} steps of {law.dt!r} s from",
        f"t = {law.t0!r} s. At step k, for the state x (every configuration, in {order} order):",
        *gap,
        f"{indent}e = x - x_ref[min(k, N)]  (a periodic configuration's error wrapped into [-period/2, period/2))",
        f"{indent}u = clip(u_ref[j] - K[j] e, {limits}),  j = min(k, N - 1)",
        *gap,
        f"{call} = floor((t - T0) / DT + {STEP_SLACK!r}) within [0, N].",
        "Configurations: " + ", ".join(law.config_names) + "; actions: " + ", ".join(law.action_names) + ".",
    ]


def rows(values: tuple[float, ...], literal, per_line: int, indent: str) -> list[str]:
    """The values as literals, `per_line` to a line, comma-separated (for an array initializer)."""
    out = []
    for i in range(0, len(values), per_line):
        out.append(indent + ", ".join(literal(v) for v in values[i : i + per_line]) + ",")
    return out


def unit_of(units: list[Unit], table: LawTable) -> Unit:
    """The unit of the law's model, which must have the law's configurations and actions; GenerationError
    otherwise (the scenario's model is not among the file's, or another model of that name)."""
    from . import GenerationError

    for unit in units:
        if unit.model.name == table.model_name:
            configs = tuple(c.name for c in unit.model.configs)
            actions = tuple(a.name for a in unit.model.actions)
            if (configs, actions) != (table.config_names, table.action_names):
                raise GenerationError(
                    f"the tracking law is for another model `{table.model_name}` (its configurations and actions"
                    " differ): generate from the scenario's model file"
                )
            return unit
    names = ", ".join(u.model.name for u in units)
    raise GenerationError(
        f"the tracking law is for model `{table.model_name}`, which is not among those generated ({names}):"
        " generate the scenario's model file (or --model it)"
    )
