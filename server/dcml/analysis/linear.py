"""`linearize(model, at)`: A = ∂f/∂x and B = ∂f/∂u at a point, over the differential
configurations, and the Kalman rank of (A, B).

The point gives configurations, actions and parameters by name; a configuration or action not given
is 0, a parameter not given takes the model's default (and must have one). The derivatives are
exact (SymPy's), evaluated as in `sampling.evaluate` (exact where rational, else at 50 digits); the
Kalman rank is the rank of [B, AB, …, Aⁿ⁻¹B] with the same tolerance as the generic ranks. A
driftless system at rest (u = 0) has A = 0, so its Kalman rank is rank G: below n unless it is
fully actuated, whatever the Lie brackets say — the note says so.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import sympy

from ..language import values as bound
from ..language.model import Model
from ..symbolic.system import deep_recursion
from . import affine
from .control import rates
from .sampling import AnalysisError, evaluate, random_points, rank, symbol


@dataclass(frozen=True)
class Linearization:
    states: tuple[str, ...]
    actions: tuple[str, ...]
    algebraic: tuple[str, ...]
    A: list[list[float]]
    B: list[list[float]]
    kalman_rank: int
    note: str | None
    #: every value used: configurations, actions, parameters (given or defaults)
    at: dict[str, float]

    def to_json(self) -> dict[str, Any]:
        return {
            "states": list(self.states),
            "algebraic": list(self.algebraic),
            "actions": list(self.actions),
            "at": dict(self.at),
            "A": self.A,
            "B": self.B,
            "kalman_rank": self.kalman_rank,
            "note": self.note,
        }


def _exact(value: float) -> sympy.Rational:
    return sympy.Rational(repr(float(value)))


def linearize(model: Model, at: Mapping[str, float], *, params: Mapping[str, float] | None = None) -> Linearization:
    """The linearization at `at` (names of configurations, actions or parameters → values; `params`
    overrides parameters). `AnalysisError` names a wrong or missing name; `SymbolicError` for a
    model with errors."""
    if not isinstance(at, Mapping) or not isinstance(params, Mapping | None):
        raise AnalysisError(
            f"give the point and the parameters by name, e.g. linearize(model, {{'theta': 0.5}}, params={{...}});"
            f" got at={at!r:.40}, params={params!r:.40}"
        )
    given = dict(at)
    given.update(params or {})
    for name, value in given.items():
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
            raise AnalysisError(f"`{name}` must be a finite number, not {value!r:.40}")
    try:
        values = bound.point(model, given)  # the core's rule: names, defaults and limits
    except bound.ValuesError as e:
        raise AnalysisError(python_message(model, e)) from None
    point = {symbol(k): _exact(v) for k, v in values.items()}
    point |= {symbol(c.name): _exact(float(c.value)) for c in model.constants}
    with deep_recursion():
        rows = rates(model)
        xs = [symbol(c.name) for c in model.differential_configs]
        us = [symbol(a.name) for a in model.actions]
        a = _matrix(rows, xs, point)
        b = _matrix(rows, us, point)
        kalman = _kalman_rank(a, b)
        note = _note(model, rows, us, values, kalman, len(xs))
    return Linearization(
        states=tuple(c.name for c in model.differential_configs),
        actions=tuple(a.name for a in model.actions),
        algebraic=tuple(c.name for c in model.algebraic_configs),
        A=[[float(v) for v in row] for row in a.tolist()],
        B=[[float(v) for v in row] for row in b.tolist()],
        kalman_rank=kalman,
        note=note,
        at=values,
    )


def python_message(model: Model, error: bound.ValuesError) -> str:
    """A binding error in the words of `linearize`'s arguments."""
    if error.reason == "missing":
        return f"parameter `{error.name}` of `{model.name}` has no default: give it a value ({error.name}=VAL)"
    if error.reason in ("unknown", "algebraic"):
        return f"{error.problem}: {error.fix}" if error.reason == "algebraic" else str(error)
    return str(error)


def _matrix(rows: list[tuple[str, sympy.Expr]], wrt: list[sympy.Symbol], point: dict) -> sympy.Matrix:
    out = []
    for name, rate in rows:
        row = []
        for w in wrt:
            value = evaluate(affine.no_delta(rate.diff(w)), point)
            if value is None:
                raise AnalysisError(f"∂d({name})/∂{w.name} has no finite real value at this point; choose another")
            row.append(value)
        out.append(row)
    return sympy.Matrix(len(rows), len(wrt), [v for r in out for v in r])


def _kalman_rank(a: sympy.Matrix, b: sympy.Matrix) -> int:
    n = a.rows
    blocks, block = [], b
    for _ in range(n):
        blocks.append(block)
        block = a * block
    columns = [list(blk.col(j)) for blk in blocks for j in range(blk.cols)]
    return rank(columns) if columns and n else 0


def _note(model: Model, rows, us, values: dict[str, float], kalman: int, n: int) -> str | None:
    split = affine.split(rows, us, random_points(model))
    driftless = split.affine and all(e == 0 for e in split.drift)
    if not driftless or any(values[u.name] != 0 for u in us):
        return None
    if kalman == n:
        return "driftless system at rest: A = 0 and B = G has full rank, so the linearization is controllable"
    return (
        f"driftless system at rest: A = 0, so the Kalman rank is rank G = {kalman} < {n}; the linearization "
        "of a driftless system at rest is never controllable unless it is fully actuated (the Lie brackets "
        "decide controllability: see the analysis)"
    )
