"""Rewriting: SymPy expressions → value-numbered graph nodes, with every sum rewritten on the way
so that it is cheap to evaluate (the list of rewrites is in `dcml.symbolic.optimize`)."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import sympy
from sympy import S

from .convert import SymbolicError
from .graph import STATE, Graph, Signed


class Builder:
    """SymPy expressions → nodes of `graph`; `ranks` gives each input name's rank, `definitions`
    the expression of each defined symbol (inlined where it is read)."""

    def __init__(self, graph: Graph, ranks: Mapping[str, int], definitions: Mapping[sympy.Symbol, sympy.Expr]):
        self.graph = graph
        self.ranks = ranks
        self.definitions = definitions
        self._nodes: dict[sympy.Expr, Signed] = {}
        self._variant: dict[sympy.Expr, bool] = {}

    def variant(self, e: sympy.Expr) -> bool:
        """Whether `e` depends on the state (directly or through a definition)."""
        hit = self._variant.get(e)
        if hit is None:
            if e.is_Symbol:
                definition = self.definitions.get(e)
                hit = self.variant(definition) if definition is not None else self.ranks[e.name] == STATE
            else:
                hit = any(self.variant(a) for a in e.args)
            self._variant[e] = hit
        return hit

    def node(self, e: sympy.Expr) -> Signed:
        if e in self._nodes:
            return self._nodes[e]
        result = self._node(e)
        self._nodes[e] = result
        return result

    def _node(self, e: sympy.Expr) -> Signed:
        g = self.graph
        if e.is_Number or e.is_NumberSymbol:
            return g.number(float(e))
        if e.is_Symbol:
            definition = self.definitions.get(e)
            if definition is not None:
                return self.node(definition)
            return g.name(e.name, self.ranks[e.name])
        if e.is_Add or e.is_Mul:
            if self.variant(e) and (e.is_Add or _scaled_sum(e, self.variant)):
                return self._collect(e)
            if e.is_Add:
                return g.sum(self.node(a) for a in e.args)
            return g.product(self.node(a) for a in e.args)
        if e.is_Pow:
            return self._power(*e.args)
        if isinstance(e, sympy.Function):
            return g.call(type(e), [self.node(a) for a in e.args])
        raise SymbolicError(f"internal: `{type(e).__name__}` cannot be generated")

    def _power(self, base: sympy.Expr, exp: sympy.Expr) -> Signed:
        g = self.graph
        if exp.is_Integer and 1 <= abs(int(exp)) <= 4:
            n = abs(int(exp))
            b = self.node(base)
            value = g.product([g.product([b, b])] * 2) if n == 4 else g.product([b] * n)
            return value if exp > 0 else g.quotient(g.number(1.0), value)
        if exp == S.Half:
            return g.call(sympy.sqrt, [self.node(base)])
        if exp == -S.Half:
            return g.quotient(g.number(1.0), g.call(sympy.sqrt, [self.node(base)]))
        if exp.is_Number:
            return g.call(sympy.Pow, [self.node(base)], exponent=exp)
        return g.call(sympy.Pow, [self.node(base), self.node(exp)])

    # -- sums ------------------------------------------------------------------------------------
    def _collect(self, e: sympy.Expr) -> Signed:
        """A state-dependent sum: terms grouped by their state-dependent factors (invariant
        coefficients summed), then factored."""
        terms: list[tuple[sympy.Expr, dict]] = []
        self._linear(e, S.One, terms)
        groups: dict[frozenset, tuple[dict, list[sympy.Expr]]] = {}
        for coefficient, factors in terms:
            key = frozenset(factors.items())
            if key in groups:
                groups[key][1].append(coefficient)
            else:
                groups[key] = (factors, [coefficient])
        items = []
        for factors, coefficients in groups.values():
            c = sympy.factor_terms(sympy.Add(*coefficients)) if len(coefficients) > 1 else coefficients[0]
            if c != 0:
                items.append((c, factors))
        return self.graph.sum(self._horner(items))

    def _linear(self, e: sympy.Expr, scale: sympy.Expr, out: list) -> None:
        """Append (invariant coefficient, {state-dependent factor: multiplicity}) terms whose sum
        is scale·e. Invariant factors are distributed over sums; state-dependent products are not
        expanded (no blow-up)."""
        if not self.variant(e):
            out.append((scale * e, {}))
            return
        if e.is_Add:
            for a in e.args:
                self._linear(a, scale, out)
            return
        factors: dict[sympy.Expr, int] = {}
        if e.is_Mul:
            invariant = [a for a in e.args if not self.variant(a)]
            variant = [a for a in e.args if self.variant(a)]
            scale = scale * sympy.Mul(*invariant)
            if len(variant) == 1 and variant[0].is_Add:
                self._linear(variant[0], scale, out)
                return
        else:
            variant = [e]
        for f in variant:
            scale = self._factor(f, scale, factors)
        out.append((scale, factors))

    def _factor(self, f: sympy.Expr, coefficient: sympy.Expr, factors: dict) -> sympy.Expr:
        """Add factor `f` to `factors`; a sum's numeric content and sign move into the coefficient
        (so x − y and 2·y − 2·x are one factor), and a negative power becomes a power of the
        reciprocal (a factor of its own, which Horner can take out)."""
        base, exp = f.args if f.is_Pow and f.args[1].is_Integer else (f, S.One)
        n = int(exp)
        if base.is_Add:
            content, primitive = base.as_content_primitive()
            if primitive.could_extract_minus_sign():
                content, primitive = -content, -primitive
            if content != 1:
                coefficient = coefficient * content**n
                base = primitive
        key = base if n > 0 else sympy.Pow(base, -1)
        factors[key] = factors.get(key, 0) + abs(n)
        return coefficient

    def _horner(self, items: list[tuple[sympy.Expr, dict]]) -> list[Signed]:
        """Terms whose sum is Σ coefficient·Π factors, the most shared factor taken out first."""
        if not items:
            return []
        items, common = self._common(items)
        counts: dict[sympy.Expr, int] = {}
        for _, factors in items:
            for f in factors:
                counts[f] = counts.get(f, 0) + 1
        best, most = None, 1
        for f, count in counts.items():
            if count > most:
                best, most = f, count
        if best is None:
            terms = [self._monomial(c, factors) for c, factors in items]
        else:
            inside, outside = [], []
            for c, factors in items:
                if best in factors:
                    rest = dict(factors)
                    rest[best] -= 1
                    if not rest[best]:
                        del rest[best]
                    inside.append((c, rest))
                else:
                    outside.append((c, factors))
            g = self.graph
            terms = [g.product([g.sum(self._horner(inside)), self.node(best)]), *self._horner(outside)]
        if common is not None:
            return [self.graph.product([self.node(common), self.graph.sum(terms)])]
        return terms

    def _common(self, items: list[tuple[sympy.Expr, dict]]) -> tuple[list, sympy.Expr | None]:
        """Take a factor common to every coefficient out of the sum when that does not add
        multiplications on the state-dependent side (a number always qualifies)."""
        if len(items) < 2:
            return items, None
        split = [c.as_coeff_Mul() for c, _ in items]
        number = abs(split[0][0])
        if any(abs(n) != number for n, _ in split):
            number = S.One
        shared: dict[sympy.Expr, int] | None = None
        for _, rest in split:
            powers = sympy.Mul.make_args(rest)
            here: dict[sympy.Expr, int] = {}
            for p in powers:
                if p != 1:
                    here[p] = here.get(p, 0) + 1
            shared = here if shared is None else {p: min(k, here[p]) for p, k in shared.items() if p in here}
        common = number * sympy.Mul(*(p**k for p, k in (shared or {}).items()))
        if common == 1:
            return items, None
        reduced = [(c / common, factors) for c, factors in items]

        def multiplications(pairs) -> int:
            return sum(1 for c, factors in pairs if factors and not (c.is_Number and abs(c) == 1))

        if 1 + multiplications(reduced) > multiplications(items):
            return items, None
        return reduced, common

    def _monomial(self, coefficient: sympy.Expr, factors: dict) -> Signed:
        parts = [self.node(coefficient)]
        for f, k in factors.items():
            parts += [self.node(f)] * k
        return self.graph.product(parts)


def _scaled_sum(e: sympy.Expr, variant: Callable[[sympy.Expr], bool]) -> bool:
    """An invariant factor times one state-dependent sum (distributed by `_collect`)."""
    parts = [a for a in e.args if variant(a)]
    return len(parts) == 1 and parts[0].is_Add
