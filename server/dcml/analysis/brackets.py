"""The Lie-bracket closure of a set of vector fields, breadth first, with its generic rank per depth.

[X, Y] = (∂Y/∂x)·X − (∂X/∂x)·Y. Depth 0 is the generators (the columns of G, and f0 with drift);
depth 1 their pairwise brackets [g_i, g_j]; depth k the brackets [g, Z] of a generator with a field
kept at depth k − 1 (right-normed brackets span the whole Lie algebra, by the Jacobi identity).
Only the fields that raise the generic rank are kept: a field in the span of the kept ones (with
smooth coefficients, where the rank is constant) brackets into that span plus brackets of kept
fields, so dropping it loses nothing. Hence the closure is reached when a depth keeps no field (the
distribution is involutive there) or the rank is n.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy

from .deadline import Deadline
from .sampling import Sampler


@dataclass
class Field:
    name: str
    vector: tuple[sympy.Expr, ...]
    depth: int
    _jacobian: list[list[sympy.Expr]] | None = field(default=None, repr=False)

    def jacobian(self, xs: list[sympy.Symbol]) -> list[list[sympy.Expr]]:
        if self._jacobian is None:
            self._jacobian = [[e.diff(x) for x in xs] for e in self.vector]
        return self._jacobian


def bracket(a: Field, b: Field, xs: list[sympy.Symbol], depth: int) -> Field:
    """[a, b], named `[a, b]`."""
    ja, jb = a.jacobian(xs), b.jacobian(xs)
    n = len(xs)
    active = [k for k in range(n) if a.vector[k] != 0 or b.vector[k] != 0]
    vector = tuple(sympy.Add(*(jb[i][k] * a.vector[k] - ja[i][k] * b.vector[k] for k in active)) for i in range(n))
    return Field(f"[{a.name}, {b.name}]", vector, depth)


@dataclass
class Closure:
    ranks: list[int]
    raised_by: list[tuple[int, str]]
    complete: bool
    stopped: str | None
    #: the generators that raised the rank of depth 0 (the others are in their span)
    independent: list[Field]


def closure(
    generators: list[Field],
    xs: list[sympy.Symbol],
    sampler: Sampler,
    deadline: Deadline,
    max_depth: int | None = None,
) -> Closure:
    n = len(xs)
    kept: list[Field] = []
    keys: dict[int, Field] = {}

    def raises(candidate: Field, current: int) -> bool:
        keys[id(candidate)] = candidate
        trial = [(id(f), f.vector) for f in [*kept, candidate]]
        return sampler.rank(trial) > current

    r = 0
    for g in generators:
        if r < n and raises(g, r):
            kept.append(g)
            r += 1
    independent = list(kept)
    ranks, raised_by = [r], []
    layer, depth = independent, 1
    stopped = None
    while r < n and layer:
        if max_depth is not None and depth > max_depth:
            stopped = f"rank ≥ {r} at depth {depth - 1}, stopped (depth limit {max_depth})"
            break
        if depth == 1:
            candidates = [(a, b) for i, a in enumerate(independent) for b in independent[i + 1 :]]
        else:
            candidates = [(g, z) for z in layer for g in independent]
        new_layer: list[Field] = []
        for a, b in candidates:
            if deadline.expired():
                stopped = f"rank ≥ {r} at depth {depth}, stopped ({deadline.describe()})"
                break
            z = bracket(a, b, xs, depth)
            if raises(z, r):
                kept.append(z)
                new_layer.append(z)
                raised_by.append((depth, z.name))
                r += 1
                if r == n:
                    break
        if stopped is not None:
            if new_layer:
                ranks.append(r)
            break
        ranks.append(r)
        if not new_layer:  # the depth added nothing: the closure is reached (involutive)
            break
        layer, depth = new_layer, depth + 1
    return Closure(ranks, raised_by, stopped is None, stopped, independent)
