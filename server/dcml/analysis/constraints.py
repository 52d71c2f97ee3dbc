"""The velocity constraints a control-affine model imposes: a basis of the annihilator of G (the
Pfaffian constraints ω(x)·ẋ = 0, or ω·ẋ = ω·f0 with drift), simplified, as DCML text over `d(x)`.

With r = rank G, pick r independent columns C and r rows P of G with G[P, C] invertible (at a
random point, so generically). For every other row j, ω_j = det(M)·e_j − (G[j, C]·adj M) on P, with
M = G[P, C], annihilates G: it is the row of the left null space whose entry j is det M, written
without division. Each ω_j is then cleared of common factors and denominators, simplified
(`trigsimp`, `factor`), freed of its numeric content and given a positive first coefficient.
"""

from __future__ import annotations

from functools import reduce

import sympy

from .deadline import Deadline
from .expression_text import dcml_text, linear_form
from .sampling import Sampler, rank


def pfaffian(
    states: list[str],
    columns: list[tuple[sympy.Expr, ...]],
    drift: tuple[sympy.Expr, ...] | None,
    sampler: Sampler,
    deadline: Deadline,
) -> tuple[list[str], bool]:
    """The constraints as text, and whether they were all simplified before the deadline."""
    n = len(states)
    values = [sampler.values(id(c), c) for c in columns]
    point = next((i for i in range(len(sampler.points)) if all(v[i] is not None for v in values)), None)
    if point is None:
        return [], True
    at = [v[point] for v in values]
    chosen: list[int] = []
    for j in range(len(columns)):
        if rank([at[k] for k in [*chosen, j]]) > len(chosen):
            chosen.append(j)
    r = len(chosen)
    pivots: list[int] = []
    for i in range(n):
        if len(pivots) < r and rank([[at[j][k] for j in chosen] for k in [*pivots, i]]) > len(pivots):
            pivots.append(i)
    g = sympy.Matrix([[columns[j][i] for j in chosen] for i in range(n)])
    m = g.extract(pivots, list(range(r))) if r else sympy.zeros(0, 0)
    det = m.det() if r else sympy.S.One
    adjugate = m.adjugate() if r > 1 else sympy.ones(1, 1) if r == 1 else sympy.zeros(0, 0)
    terms = [f"d({s})" for s in states]
    out, simplified = [], True
    for j in (i for i in range(n) if i not in pivots):
        omega = [sympy.S.Zero] * n
        omega[j] = det
        if r:
            row = g.extract([j], list(range(r))) * adjugate
            for k, p in enumerate(pivots):
                omega[p] = -row[k]
        done = not deadline.expired()
        omega = _simplest(omega, full=done)
        simplified &= done
        lhs = linear_form(omega, terms)
        if drift is None or all(e == 0 for e in drift):
            out.append(f"{lhs} = 0")
        else:
            rhs = sympy.Add(*(w * f for w, f in zip(omega, drift, strict=True)))
            rhs = _tidy(rhs) if done else rhs
            out.append(f"{lhs} = {dcml_text(rhs)}")
    return out, simplified


def _tidy(expr: sympy.Expr) -> sympy.Expr:
    return sympy.factor_terms(sympy.trigsimp(sympy.cancel(expr)))


def _simplest(omega: list[sympy.Expr], full: bool) -> list[sympy.Expr]:
    """ω up to a nonzero factor: no denominators, no common factor, simplified, integer content 1,
    first coefficient positive."""
    omega = _without_common_factors(omega)
    if full:
        omega = [sympy.factor(sympy.trigsimp(e)) for e in omega]
        omega = _without_common_factors(omega)
    numbers = [e.as_coeff_Mul()[0] for e in omega if e != 0]
    if numbers and all(c.is_Rational for c in numbers):
        content = sympy.Rational(reduce(sympy.igcd, (c.p for c in numbers)), reduce(sympy.ilcm, (c.q for c in numbers)))
        omega = [e / content for e in omega]
    first = next((e for e in omega if e != 0), None)
    if first is not None and first.could_extract_minus_sign():
        omega = [-e for e in omega]
    return omega


def _without_common_factors(omega: list[sympy.Expr]) -> list[sympy.Expr]:
    omega = [sympy.together(e) for e in omega]
    denominators = [sympy.fraction(e)[1] for e in omega if e != 0]
    if denominators:
        common = sympy.lcm_list(denominators)
        omega = [sympy.cancel(e * common) for e in omega]
    nonzero = [e for e in omega if e != 0]
    if nonzero:
        factor = sympy.gcd_list(nonzero)
        if factor != 0:
            omega = [sympy.cancel(e / factor) for e in omega]
    return omega
