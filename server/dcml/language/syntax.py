"""The syntax tree of one model, as the parser builds it: immutable nodes with spans.

Expression nodes are plain frozen dataclasses. ``depth`` counts the levels of nesting around the
deepest leaf: parentheses, calls, signs and operators, where a chain of one precedence level
(`a + b - c + …`, `a * b / c`) counts once however long it is. The parser refuses deep input so
that the walkers downstream (checker, SymPy conversion, code generators) stay within bounds.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

from .builtins import EQUATIONS_RANK, Kind, section_rank
from .positions import Span


@dataclass(frozen=True, slots=True)
class Number:
    span: Span
    value: float
    text: str
    depth: int = 0


@dataclass(frozen=True, slots=True)
class Name:
    """A name used as a value: a declared name or a predefined constant."""

    span: Span
    name: str
    depth: int = 0


@dataclass(frozen=True, slots=True)
class Derivative:
    """``d(name)``: the time derivative of a configuration variable."""

    span: Span
    name: str
    name_span: Span
    depth: int = 0


@dataclass(frozen=True, slots=True)
class Call:
    span: Span
    function: str
    function_span: Span
    args: tuple[Expr, ...]
    depth: int


@dataclass(frozen=True, slots=True)
class Unary:
    span: Span
    op: str  # "-" or "+"
    operand: Expr
    depth: int


@dataclass(frozen=True, slots=True)
class Binary:
    span: Span
    op: str  # one of + - * / ^
    left: Expr
    right: Expr
    depth: int


Expr = Number | Name | Derivative | Call | Unary | Binary


def walk(expr: Expr) -> Iterator[Expr]:
    """Every node of an expression, parents before children, left to right (no recursion)."""
    stack = [expr]
    while stack:
        node = stack.pop()
        yield node
        if isinstance(node, Binary):
            stack.append(node.right)
            stack.append(node.left)
        elif isinstance(node, Unary):
            stack.append(node.operand)
        elif isinstance(node, Call):
            stack.extend(reversed(node.args))


@dataclass(frozen=True, slots=True)
class Bounds:
    """`in [lower, upper]` (or `[lower, upper)`, `upper_open`): a declared name's limits. The values
    are the folded expressions (None until the checker folds them, or when they cannot be computed:
    the checker says why). `span` runs from `in` to the closing bracket."""

    lower: Expr
    upper: Expr
    lower_value: float | None
    upper_value: float | None
    upper_open: bool
    span: Span


@dataclass(frozen=True, slots=True)
class Decl:
    """A declared name. Constants carry their value; any name may carry a default (`= expr`, meant
    for parameters), `periodic` (meant for configurations) and limits (`in [lo, hi]`): the checker
    reports each where it does not belong."""

    name: str
    span: Span
    kind: Kind
    doc: str | None = None
    value: float | None = None
    value_text: str | None = None
    default: Expr | None = None
    #: The default folded to a number (None when there is none or it cannot be computed).
    default_value: float | None = None
    bounds: Bounds | None = None
    periodic: bool = False
    periodic_span: Span | None = None

    @property
    def range(self) -> tuple[float, float] | None:
        """The numeric interval the value lies in: the limits, else [-pi, pi) for a periodic name;
        None when unbounded (or the limits cannot be computed)."""
        bounds = self.bounds
        if bounds is not None:
            if bounds.lower_value is None or bounds.upper_value is None:
                return None
            return bounds.lower_value, bounds.upper_value
        if self.periodic:
            return -math.pi, math.pi
        return None

    def expressions(self) -> Iterator[Expr]:
        """The default and limit expressions, in text order."""
        if self.default is not None:
            yield self.default
        if self.bounds is not None:
            yield self.bounds.lower
            yield self.bounds.upper


@dataclass(frozen=True, slots=True)
class Section:
    keyword: str  # PACKAGE, ACTION, PARAM, CONST, CONFIG or VAR
    span: Span
    keyword_span: Span
    decls: tuple[Decl, ...] = ()
    package: str | None = None
    #: True when the section had a syntax error: its names are the ones that could be salvaged.
    broken: bool = False

    @property
    def rank(self) -> int:
        """Its place in the paper's order of sections."""
        return section_rank(self.keyword)


@dataclass(frozen=True, slots=True)
class Equation:
    """``target = expr;`` or ``d(target) = expr;``. ``expr`` is None when it could not be parsed."""

    span: Span
    target: str
    target_span: Span
    derivative: bool
    expr: Expr | None

    @property
    def label(self) -> str:
        return f"d({self.target})" if self.derivative else self.target

    @property
    def rank(self) -> int:
        """Equations come after every section."""
        return EQUATIONS_RANK


Item = Section | Equation


@dataclass(frozen=True, slots=True)
class ModelSyntax:
    name: str
    name_span: Span
    span: Span
    begin_span: Span
    doc: str | None
    items: tuple[Item, ...]
    end_span: Span | None  # None when `END;` is missing
