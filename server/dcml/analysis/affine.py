"""The control-affine split f(x, u) = f0(x) + G(x)·u, exact.

f is affine in the actions exactly when G = ∂f/∂u does not depend on them (then f − G·u does not
either, and it is f0 = f(x, 0)). G and f0 are SymPy's exact expressions. Whether an entry of G
depends on an action is read from its free symbols; only when it reads one is it evaluated at
random points with two values of the actions (a difference at 50 digits proves the dependence;
none means the actions cancel, as in sin(u)^2 + cos(u)^2, and the entry is taken at u = 0). The
derivatives drop the Dirac deltas of step-like builtins (zero almost everywhere), so `abs(u)` or
`max(u, 0)` still show as nonlinear: their derivative depends on u. When f is not affine, the
first equation (in configuration order) where an action enters nonlinearly is named, with the
smallest subexpression that does it."""

from __future__ import annotations

from dataclasses import dataclass

import sympy

from .expression_text import dcml_text
from .sampling import RELATIVE_TOLERANCE, evaluate


@dataclass(frozen=True)
class Split:
    affine: bool
    #: f0 and the columns of G (one per action), over the differential configurations; empty when not affine
    drift: tuple[sympy.Expr, ...] = ()
    columns: tuple[tuple[sympy.Expr, ...], ...] = ()
    #: "`d(y)` uses `tan(phi)` and `phi` is an action"
    reason: str | None = None
    #: the action that enters nonlinearly
    action: str | None = None


#: Largest expression `_vanishes` hands to `sympy.simplify` (which can take minutes on a large one).
_SIMPLIFY_OPS = 200


def no_delta(expr: sympy.Expr) -> sympy.Expr:
    """`expr` with every DiracDelta (the derivative of a step, e.g. of abs or sign) taken as 0."""
    if expr.has(sympy.DiracDelta):
        expr = expr.replace(lambda e: isinstance(e, sympy.DiracDelta), lambda e: sympy.S.Zero)
    return expr


def _reads(expr: sympy.Expr, actions: list[sympy.Symbol]) -> list[sympy.Symbol]:
    free = expr.free_symbols
    return [u for u in actions if u in free]


def _independent(
    expr: sympy.Expr, actions: list[sympy.Symbol], points: list[dict[sympy.Symbol, sympy.Expr]]
) -> sympy.Expr | None:
    """`expr` without the actions, or None if it depends on one. An expression that reads an action
    is compared at random points with the actions at two random values each: a difference proves
    the dependence (no simplification of a large expression needed); none means the actions cancel
    (as in sin(u)^2 + cos(u)^2), and the expression at u = 0 is the same function."""
    if not _reads(expr, actions):
        return expr
    for point in points:
        values = [evaluate(expr, point | {u: sympy.Rational(k + 2, 3 + k) for u in actions}) for k in (0, 5)]
        if None in values or _differ(*values):
            return None
    return expr.xreplace({u: sympy.S.Zero for u in actions})


def _differ(a, b) -> bool:
    scale = max(abs(a), abs(b))
    return scale != 0 and abs(a - b) > scale * RELATIVE_TOLERANCE


def split(
    rows: list[tuple[str, sympy.Expr]], actions: list[sympy.Symbol], points: list[dict[sympy.Symbol, sympy.Expr]]
) -> Split:
    """The split of f, given as (configuration, rate) rows over the differential configurations;
    `points` are random values of everything but the actions (`sampling.random_points`)."""
    columns: list[list[sympy.Expr]] = [[] for _ in actions]
    for name, rate in rows:
        for j, u in enumerate(actions):
            entry = _independent(no_delta(rate.diff(u)), actions, points)
            if entry is None:
                return _nonlinear(name, rate, actions)
            columns[j].append(entry)
    at_rest = {u: sympy.S.Zero for u in actions}
    drift = tuple(sympy.factor_terms(rate.xreplace(at_rest)) for _, rate in rows)
    drift = tuple(e if e == 0 or not _vanishes(e, points) else sympy.S.Zero for e in drift)
    return Split(True, drift, tuple(tuple(c) for c in columns))


def _vanishes(expr: sympy.Expr, points: list[dict[sympy.Symbol, sympy.Expr]]) -> bool:
    """A drift entry that is zero without looking it (sin(x)^2 + cos(x)^2 - 1): zero at every random
    point, and simplified to zero if it is small enough to simplify."""
    values = [evaluate(expr, p) for p in points]
    if any(v is None or (v != 0 and not abs(v) < RELATIVE_TOLERANCE) for v in values):
        return False
    # zero at every point to 50 digits: confirmed by simplification when that is cheap
    return sympy.count_ops(expr) > _SIMPLIFY_OPS or sympy.simplify(expr) == 0


def _nonlinear(name: str, rate: sympy.Expr, actions: list[sympy.Symbol]) -> Split:
    """Which action of this equation enters nonlinearly, and where."""
    for u in actions:
        if u in no_delta(rate.diff(u)).free_symbols:  # ∂²f/∂u² ≢ 0 (or a step in u)
            where = _smallest(rate, u, actions)
            text = dcml_text(where) if where is not None else dcml_text(rate)
            return Split(False, reason=f"`d({name})` uses `{text}` and `{u.name}` is an action", action=u.name)
    # linear in each action alone: a product of two of them
    for u in actions:
        where = _smallest(rate, u, actions)
        if where is not None:
            others = [v.name for v in _reads(where, actions) if v != u]
            pair = f"`{u.name}` and `{others[0]}`" if others else f"`{u.name}`"
            return Split(
                False, reason=f"`d({name})` uses `{dcml_text(where)}`, a product of the actions {pair}", action=u.name
            )
    return Split(False, reason=f"`d({name})` is not affine in the actions", action=None)


def _smallest(expr: sympy.Expr, u: sympy.Symbol, actions: list[sympy.Symbol]) -> sympy.Expr | None:
    """The smallest subexpression through which `u` enters nonlinearly (a function of it, a power
    of it, or a product of it with another factor that reads an action), None if it enters linearly."""
    if u not in expr.free_symbols or expr == u:
        return None
    if expr.is_Add:
        return next((found for a in expr.args if (found := _smallest(a, u, actions)) is not None), None)
    if expr.is_Mul:
        readers = [a for a in expr.args if _reads(a, actions)]
        mine = [a for a in readers if u in a.free_symbols]
        if len(readers) > 1:
            inner = next((found for a in mine if (found := _smallest(a, u, actions)) is not None), None)
            return inner if inner is not None else sympy.Mul(*readers)
        return _smallest(mine[0], u, actions)
    # a function or a power of something that reads u: the innermost one that does
    inner = (_smallest(a, u, actions) for a in expr.args if u in a.free_symbols)
    return next((found for found in inner if found is not None), expr)
