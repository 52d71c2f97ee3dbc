"""Printing arithmetic: a scheduled kernel's `+ - * /` and negations as text, identically in every
dialect (all five share C's operators and precedence), with the fewest parentheses and negations
that keep the evaluation order. Names, numbers and calls are printed by the dialect's printer
(`dcml.symbolic.printing`), which `Writer` asks for them through its public methods: `literal`,
`read` and `with_placeholders`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Protocol

import sympy
from sympy import S

from .graph import COMMUTATIVE, LEAVES, Graph, Signed
from .optimize import Plan

_ATOM, _UNARY, _PRODUCT, _SUM = 4, 3, 2, 1
_LEVEL = {"add": _SUM, "sub": _SUM, "mul": _PRODUCT, "div": _PRODUCT, "neg": _UNARY}
_SYMBOL = {"add": " + ", "sub": " - ", "mul": "*", "div": "/"}


class Printer(Protocol):
    """What printing arithmetic needs of a dialect (`printing.Dialect` is one)."""

    def read(self, name: str) -> str:
        """How the target reads a model name."""
        ...

    def literal(self, value: float) -> str:
        """A double literal."""
        ...

    def with_placeholders(self, texts: list[str], expr: sympy.Expr) -> str:
        """A call over placeholder symbols, placeholder i standing for the printed `texts[i]`."""
        ...


def write(
    plan: Plan, printer: Printer, temporary: Callable[[int], str], divide: int | None = None
) -> tuple[list[tuple[str, str]], list[str], list]:
    """`plan` printed with `printer` (a dialect of `printing`), temporaries named `temporary(i)`:
    the temporaries as (name, expression), the output expressions, and per output its last
    operation ("add", "sub", "mul", "div" or "neg") with the printed operands, or None for a
    name, number or call (to compute an output straight into its place: NumPy's `out=`).
    `divide`: print x·(1/d) as x/d where 1/d has no other use and d has at least that rank
    (interpreted targets, where the division saves an operation and latency does not matter)."""
    names = {node: temporary(i) for i, node in enumerate(plan.temporaries)}
    writer = Writer(plan.graph, printer, names, divide)
    temps = [(names[node], writer.expression(node, defining=True)) for node in plan.temporaries]
    return temps, [writer.output(o) for o in plan.outputs], [writer.operation(o) for o in plan.outputs]


#: Prefix of the symbols that stand for a call's printed arguments (`with_placeholders`): a name
#: no DCML identifier can have.
PLACEHOLDER = "dcml.arg."


class Writer:
    """Prints the nodes of `graph`, nodes in `names` (the temporaries) by their name."""

    def __init__(self, graph: Graph, printer: Printer, names: Mapping[int, str], divide: int | None = None):
        self.graph = graph
        self.printer = printer
        self.names = names
        self.divide = divide

    def output(self, value: Signed) -> str:
        if value is None:
            return self.printer.literal(0.0)
        sign, node = value
        if sign > 0:
            return self.expression(node)
        negated = self._negated(node)
        if negated is not None:
            return negated[0]
        text, level = self._text(node)
        return "-" + (text if level >= _UNARY else f"({text})")

    def expression(self, node: int, defining: bool = False) -> str:
        return self._text(node, defining)[0]

    def operation(self, value: Signed) -> tuple[str, tuple[str, ...]] | None:
        if value is None:
            return None
        sign, node = value
        key = self.graph.nodes[node]
        op = key[0]
        atomic = node in self.names or op in LEAVES or op == "call"
        if sign < 0:
            if atomic:
                return "neg", (self.expression(node),)
            if op == "sub":
                return "sub", (self.expression(key[2]), self.expression(key[1]))
            return None
        if atomic or op == "neg":
            return None
        division = self._division(key)
        if division is not None:
            return "div", (self.expression(division[0]), self.expression(division[1]))
        a, b = self._operands(key)
        return op, (self.expression(a), self.expression(b))

    def _text(self, node: int, defining: bool = False) -> tuple[str, int]:
        if not defining and node in self.names:
            return self.names[node], _ATOM
        key = self.graph.nodes[node]
        op = key[0]
        if op == "in":
            return self.printer.read(key[1]), _ATOM
        if op == "num":
            return self.printer.literal(key[1]), _ATOM
        if op == "call":
            return self._call(key), _ATOM
        if op == "neg":
            negated = self._negated(key[1])
            if negated is not None:
                return negated
            text, level = self._text(key[1])
            return "-" + (text if level > _UNARY else f"({text})"), _UNARY
        division = self._division(key)
        if division is not None:
            return self._binary("div", self._text(division[0]), self._text(division[1])), _PRODUCT
        a, b = self._operands(key)
        return self._binary(op, self._text(a), self._text(b)), _LEVEL[op]

    def _division(self, key: tuple) -> tuple[int, int] | None:
        """(x, d) where a product x·(1/d) is to be printed x/d (see `write`)."""
        if key[0] == "mul" and self.divide is not None:
            for x, r in ((key[1], key[2]), (key[2], key[1])):
                d = self._reciprocal(r)
                if d is not None and self.graph.rank[d] >= self.divide:
                    return x, d
        return None

    def _reciprocal(self, node: int) -> int | None:
        """d where `node` is an inlined 1/d."""
        key = self.graph.nodes[node]
        if node not in self.names and key[0] == "div" and self.graph.is_number(key[1], 1.0):
            return key[2]
        return None

    def _operands(self, key: tuple) -> tuple[int, int]:
        """Operands in printing order: a number first, then the compound operand (the
        accumulated part of a product or sum), as the evaluation order has it."""
        op, a, b = key
        if op in COMMUTATIVE:
            nodes = self.graph.nodes
            a_atomic = a in self.names or nodes[a][0] in LEAVES or nodes[a][0] == "call"
            b_atomic = b in self.names or nodes[b][0] in LEAVES or nodes[b][0] == "call"
            if nodes[a][0] != "num" and (nodes[b][0] == "num" or (a_atomic and not b_atomic)):
                a, b = b, a
        return a, b

    def _negated(self, node: int) -> tuple[str, int] | None:
        """The value's negation printed without a negation operator where that is exact: b - a
        for a - b, a negative leading literal (-0.5*x for -(0.5*x)), -a - b for -(a + b) when a
        can be negated so."""
        if node in self.names:
            return None
        key = self.graph.nodes[node]
        op = key[0]
        if op == "num":
            return "-" + self.printer.literal(key[1]), _UNARY
        if op == "neg":
            return self._text(key[1])
        if op == "sub":
            return self._binary("sub", self._text(key[2]), self._text(key[1])), _SUM
        if op == "add":
            for x, y in ((key[1], key[2]), (key[2], key[1])):
                negated = self._negated(x)
                if negated is not None and negated[1] >= _SUM:
                    return self._binary("sub", negated, self._text(y)), _SUM
            return None
        if op in ("mul", "div"):
            a, b = self._operands(key)
            division = self._division(key)
            if division is not None:
                op, (a, b) = "div", division
            left = self._negated(a)
            if left is not None:
                return self._binary(op, left, self._text(b)), _PRODUCT
            right = self._negated(b)
            if right is not None and right[1] == _SUM:  # a*(c - d), never a*-c
                return self._binary(op, self._text(a), right), _PRODUCT
        return None

    @staticmethod
    def _binary(op: str, left: tuple[str, int], right: tuple[str, int]) -> str:
        level = _LEVEL[op]
        (a, a_level), (b, b_level) = left, right
        if a_level < level:
            a = f"({a})"
        if b_level <= level:  # keep the association: a - (b + c), a/(b*c)
            b = f"({b})"
        return a + _SYMBOL[op] + b

    def _call(self, key: tuple) -> str:
        function, exponent, args = key[1], key[2], key[3:]
        texts = []
        for a in args:
            text, level = self._text(a)
            # A power's base may be printed with an operator (`b**7` in Python).
            texts.append(text if level == _ATOM or function is not sympy.Pow else f"({text})")
        placeholders = [sympy.Symbol(f"{PLACEHOLDER}{i}", real=True) for i in range(len(texts))]
        if exponent is not None:
            expr = sympy.Pow(placeholders[0], exponent, evaluate=False)
        elif function is sympy.sqrt:
            expr = sympy.Pow(placeholders[0], S.Half, evaluate=False)
        else:
            expr = function(*placeholders, evaluate=False)
        return self.printer.with_placeholders(texts, expr)
