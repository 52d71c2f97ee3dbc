"""Generic ranks, taken at random points.

The rank of a matrix of functions is generic (its largest value, reached on an open dense set) and
is found at random points with probability 1. A point gives every differential configuration and
every parameter a random rational value (inside its limits where it has them, parameters near
their defaults otherwise; constants their own values). At each point the matrix is evaluated:

- **exactly** when every entry is rational there (polynomial and rational models: no
  transcendental function survives the substitution), and the rank is SymPy's exact rank over the
  rationals;
- **numerically** otherwise (sin(3/7) is not rational): every entry evaluated with `DIGITS`
  significant digits (SymPy's evalf, which guards against cancellation), and the rank is the number
  of singular values above `RELATIVE_TOLERANCE` times the largest (mpmath's SVD at the same
  precision). An entry that is zero but not simplified to zero evaluates to ~1e-50 of its terms,
  thirty orders of magnitude below the tolerance, and a model's honest entries are far above it.

The generic rank is the largest rank over `POINTS` points (a point that happens to be special only
lowers its own rank). A point where some entry is not a finite real number (outside the domain of a
sqrt or a log, a division by zero) is dropped.
"""

from __future__ import annotations

import math
import random
from collections.abc import Iterable, Sequence

import mpmath
import sympy

from ..language.model import Model

DIGITS = 50
RELATIVE_TOLERANCE = mpmath.mpf("1e-20")
POINTS = 3
#: One seed: the same model text gets the same points, so its analysis is reproducible.
SEED = 12


class AnalysisError(Exception):
    """The analysis cannot go on (a model whose functions have no real value at any sampled point)."""


Value = sympy.Rational | sympy.Float


def _rational(value: float) -> sympy.Rational:
    return sympy.Rational(repr(float(value)))


def _pick(rng: random.Random, lower: float, upper: float, default: float | None, positive: bool) -> sympy.Rational:
    """A random rational well inside [lower, upper]; near the default (or in a modest range) when unbounded."""
    if math.isfinite(lower) and math.isfinite(upper) and upper > lower:
        value = lower + (upper - lower) * rng.uniform(0.1, 0.9)
    elif math.isfinite(lower):
        value = lower + rng.uniform(0.2, 2.0)
    elif math.isfinite(upper):
        value = upper - rng.uniform(0.2, 2.0)
    elif default is not None and default != 0:
        value = default * rng.uniform(0.5, 1.5)
    else:
        value = rng.uniform(0.2, 2.0) * (1 if positive or rng.random() < 0.5 else -1)
    rounded = sympy.Rational(round(value * 1000), 1000)
    inside = (not math.isfinite(lower) or rounded > lower) and (not math.isfinite(upper) or rounded < upper)
    return rounded if inside and rounded != 0 else _rational(value)


def random_points(model: Model, count: int = POINTS, seed: int = SEED) -> list[dict[sympy.Symbol, sympy.Rational]]:
    """`count` random points: differential configurations, parameters and constants by symbol."""
    rng = random.Random(seed)
    bounds = dict(zip((c.name for c in model.configs), model.config_bounds, strict=True))
    points = []
    for _ in range(count):
        point: dict[sympy.Symbol, sympy.Rational] = {}
        for c in model.differential_configs:
            point[symbol(c.name)] = _pick(rng, *bounds[c.name], None, positive=False)
        for p in model.params:
            lower, upper = p.range or (-math.inf, math.inf)
            point[symbol(p.name)] = _pick(rng, lower, upper, p.default_value, positive=True)
        for c in model.constants:
            point[symbol(c.name)] = _rational(float(c.value))
        points.append(point)
    return points


def symbol(name: str) -> sympy.Symbol:
    """The symbol the symbolic layer gives a model's name (equal to it: same name, real)."""
    return sympy.Symbol(name, real=True)


def evaluate(expr: sympy.Expr, point: dict[sympy.Symbol, sympy.Expr]) -> Value | None:
    """`expr` at `point`: a rational when exact, else a `DIGITS`-digit float; None if not a finite real."""
    value = expr.xreplace(point)
    if value.is_Rational:
        return value
    value = value.evalf(DIGITS)
    if value.is_Rational or (value.is_Float and value.is_finite):
        return value
    return None


def rank(columns: Sequence[Sequence[Value]]) -> int:
    """The rank of the matrix whose columns are given (all of one length)."""
    columns = [c for c in columns if any(v != 0 for v in c)]
    if not columns:
        return 0
    if all(v.is_Rational for c in columns for v in c):
        return sympy.Matrix(columns).rank()
    with mpmath.workdps(DIGITS):
        rows = [[mpmath.mpf(v.p) / v.q if v.is_Rational else mpmath.mpf(v) for v in c] for c in columns]
        matrix = mpmath.matrix(rows)  # one row per column: the rank is the same
        if matrix.rows < matrix.cols:
            matrix = matrix.T
        values = mpmath.svd_r(matrix, compute_uv=False)
        largest = max(abs(v) for v in values)
        return sum(1 for v in values if abs(v) > largest * RELATIVE_TOLERANCE)


class Sampler:
    """Vector fields evaluated at the random points, and the generic rank of sets of them."""

    def __init__(self, model: Model, count: int = POINTS) -> None:
        self.points = random_points(model, count)
        self._values: dict[int, list[list[Value] | None]] = {}

    def values(self, key: int, vector: Iterable[sympy.Expr]) -> list[list[Value] | None]:
        """The field's values at each point (None at a point where it has no finite real value)."""
        if key not in self._values:
            vector = list(vector)
            per_point: list[list[Value] | None] = []
            for point in self.points:
                found = [evaluate(e, point) for e in vector]
                per_point.append(None if any(v is None for v in found) else found)
            self._values[key] = per_point
        return self._values[key]

    def rank(self, fields: Sequence[tuple[int, Sequence[sympy.Expr]]]) -> int:
        """The generic rank of the fields (key, vector): the largest rank over the points where
        every one of them has a value."""
        tables = [self.values(key, vector) for key, vector in fields]
        best = None
        for i in range(len(self.points)):
            columns = [table[i] for table in tables]
            if any(c is None for c in columns):
                continue
            found = rank(columns)
            best = found if best is None else max(best, found)
        if best is None:
            if not fields:
                return 0
            raise AnalysisError(
                "the model's functions have no finite real value at any of the random points "
                "(outside the domain of a sqrt, log, asin or acos?); give its configurations limits"
            )
        return best
