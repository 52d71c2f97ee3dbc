"""Value numbering: a kernel's arithmetic as a graph in which each distinct operation is one node.

Common subexpressions are shared by construction (no separate CSE pass). Nodes are numbered in the
order they are made, so a node's operands always have smaller numbers (the ids are a topological
order). Sums and products are built canonically: the terms of a sum and the factors of a product
are ordered by rank, then node, a sum and its negation are one node used with opposite signs, and
the numbers of a product are multiplied once (see `Graph.sum` and `Graph.product`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from .convert import SymbolicError

#: A node used with a sign: (+1 or -1, node id); None is zero.
Signed = tuple[int, int] | None

#: Ranks order the factors of products and the terms of sums, so that the part that does not
#: depend on the state is evaluated first, as one value.
NUMBER, PARAMETER, ACTION, STATE = 0, 1, 2, 3
#: Operations whose operands may be swapped.
COMMUTATIVE = frozenset(["add", "mul"])
#: Nodes without operands: inputs (model names) and numbers.
LEAVES = frozenset(["in", "num"])


class Graph:
    """Value-numbered nodes: ("in", name), ("num", value >= 0), ("neg", a), ("add"|"sub"|"mul"|
    "div", a, b) and ("call", function, exponent or None, *arguments)."""

    def __init__(self) -> None:
        self.nodes: list[tuple] = []
        self.rank: list[int] = []
        self._index: dict[tuple, int] = {}
        self._sums: dict[tuple, tuple[int, int]] = {}  # canonical terms → (node, its orientation)

    def _make(self, key: tuple, rank: int) -> int:
        found = self._index.get(key)
        if found is None:
            found = len(self.nodes)
            self.nodes.append(key)
            self.rank.append(rank)
            self._index[key] = found
        return found

    def _binary(self, op: str, a: int, b: int) -> int:
        if op in COMMUTATIVE and b < a:
            a, b = b, a
        return self._make((op, a, b), max(self.rank[a], self.rank[b]))

    def is_number(self, node: int, value: float | None = None) -> bool:
        key = self.nodes[node]
        return key[0] == "num" and (value is None or key[1] == value)

    # -- constructors returning signed nodes ---------------------------------------------------
    def number(self, value: float) -> Signed:
        if value == 0:
            return None
        return (1 if value > 0 else -1, self._make(("num", abs(value)), NUMBER))

    def name(self, name: str, rank: int) -> Signed:
        return (1, self._make(("in", name), rank))

    def materialize(self, value: Signed) -> int:
        """The node of `value` itself (a negation node for a negative sign)."""
        if value is None:
            return self._make(("num", 0.0), NUMBER)
        sign, node = value
        return node if sign > 0 else self._make(("neg", node), self.rank[node])

    def call(self, function, arguments: Sequence[Signed], exponent=None) -> Signed:
        ids = tuple(self.materialize(a) for a in arguments)
        return (1, self._make(("call", function, exponent, *ids), max((self.rank[i] for i in ids), default=NUMBER)))

    def sum(self, terms: Iterable[Signed]) -> Signed:
        """Σ terms (in rank, then node order), built positive when a term is: a − b is
        `a - b`, and -a - b is -(a + b). A sum and its negation are one node: the first one built
        is kept, and the other is that node with a negative sign. A longer sum starts from a sum
        of two of its terms built before, if any, then adds one term at a time."""
        rest = sorted((t for t in terms if t is not None), key=lambda t: (self.rank[t[1]], t[1]))
        if len(rest) < 2:
            return rest[0] if rest else None
        first = rest[0][0]  # the canonical orientation: first term positive
        key = tuple((s * first, node) for s, node in rest)
        hit = self._sums.get(key)
        if hit is not None:
            node, orientation = hit
            return (first * orientation, node)
        if len(rest) == 2:
            (sa, a), (sb, b) = rest
            overall = 1 if sa > 0 or sb > 0 else -1
            if sa * overall > 0:
                result = (overall, self._binary("add" if sb * overall > 0 else "sub", a, b))
            else:
                result = (overall, self._binary("sub", b, a))
        else:
            pairs = ((i, j) for i in range(min(len(rest), 16)) for j in range(i + 1, min(len(rest), 16)))
            i, j = next((ij for ij in pairs if self._pair_key(rest[ij[0]], rest[ij[1]]) in self._sums), (0, 1))
            result = self.sum([rest[i], rest[j]])
            for k, t in enumerate(rest):
                if k not in (i, j):
                    result = self.sum([result, t])
        self._sums[key] = (result[1], result[0] * first)
        return result

    def _pair_key(self, a: tuple[int, int], b: tuple[int, int]) -> tuple:
        (sa, na), (sb, nb) = sorted((a, b), key=lambda t: (self.rank[t[1]], t[1]))
        return ((1, na), (sb * sa, nb))

    def product(self, factors: Iterable[Signed]) -> Signed:
        sign, coefficient, rest = 1, 1.0, []
        for f in factors:
            if f is None:
                return None
            sign *= f[0]
            key = self.nodes[f[1]]
            if key[0] == "num":
                coefficient *= key[1]
            else:
                rest.append(f[1])
        rest.sort(key=lambda n: (self.rank[n], n))
        if coefficient != 1.0 or not rest:
            rest.insert(0, self._make(("num", coefficient), NUMBER))
        acc = rest[0]
        for node in rest[1:]:
            acc = self._binary("mul", acc, node)
        return (sign, acc)

    def quotient(self, numerator: Signed, denominator: Signed) -> Signed:
        if denominator is None:
            raise SymbolicError("division by zero: the generated code would divide by zero here")
        if numerator is None:
            return None
        (s1, a), (s2, b) = numerator, denominator
        if self.is_number(b, 1.0):
            return (s1 * s2, a)
        return (s1 * s2, self._binary("div", a, b))


def children(key: tuple) -> tuple[int, ...]:
    """The operand nodes of a node's key."""
    op = key[0]
    if op in LEAVES:
        return ()
    if op == "call":
        return key[3:]
    return key[1:]


def references(graph: Graph, outputs: Sequence[Signed]) -> dict[int, int]:
    """Nodes reachable from `outputs` → number of references to each (from the outputs and from
    reachable nodes)."""
    uses: dict[int, int] = {}
    stack = [o[1] for o in outputs if o is not None]
    for node in stack:
        uses[node] = uses.get(node, 0) + 1
    seen: set[int] = set()
    while stack:
        node = stack.pop()
        if node in seen:
            continue
        seen.add(node)
        for child in children(graph.nodes[node]):
            uses[child] = uses.get(child, 0) + 1
            stack.append(child)
    return uses
