"""The one table of the language's reserved words, predefined constants and functions.

Everything that needs these lists (checker, completion, hover, code generators, editor grammars)
reads them from here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum


class Kind(StrEnum):
    """What a declared name is; the value is the section keyword that declares it."""

    ACTION = "ACTION"
    PARAM = "PARAM"
    CONST = "CONST"
    CONFIG = "CONFIG"
    VAR = "VAR"

    @property
    def noun(self) -> str:
        return _NOUNS[self]


_NOUNS = {
    Kind.ACTION: "action",
    Kind.PARAM: "parameter",
    Kind.CONST: "constant",
    Kind.CONFIG: "configuration variable",
    Kind.VAR: "variable",
}


@dataclass(frozen=True)
class SectionDef:
    """A section of a model: its keyword, its rank in the paper's order, what its names are."""

    keyword: str
    rank: int  # PACKAGE 0, ACTION 1, …; equations come after every section (EQUATIONS_RANK)
    kind: Kind | None  # the kind of the names it declares; None for PACKAGE, which declares none
    required: bool  # a model without it is an error


def _sections(*rows: tuple[Kind | str, bool]) -> dict[str, SectionDef]:
    return {
        str(k): SectionDef(str(k), rank, k if isinstance(k, Kind) else None, required)
        for rank, (k, required) in enumerate(rows)
    }


#: The sections, in the paper's order (PACKAGE first, equations after all sections).
SECTIONS: dict[str, SectionDef] = _sections(
    ("PACKAGE", False),
    (Kind.ACTION, True),
    (Kind.PARAM, False),
    (Kind.CONST, False),
    (Kind.CONFIG, True),
    (Kind.VAR, False),
)
SECTION_ORDER: tuple[str, ...] = tuple(SECTIONS)
SECTION_KEYWORDS: frozenset[str] = frozenset(SECTIONS)
#: The rank of an equation: after every section.
EQUATIONS_RANK = len(SECTIONS)
#: Sections a model must have (equations are required too).
REQUIRED_SECTIONS: tuple[str, ...] = tuple(k for k, s in SECTIONS.items() if s.required)


def section_rank(keyword: str) -> int:
    """Where a statement headed by `keyword` goes in the paper's order (an equation: last)."""
    section = SECTIONS.get(keyword)
    return EQUATIONS_RANK if section is None else section.rank


#: Keywords that open and close a model; the others open a section.
MODEL_KEYWORDS: tuple[str, ...] = ("BEGIN", "END")
KEYWORDS: tuple[str, ...] = (*MODEL_KEYWORDS, *SECTION_ORDER)
#: The derivative operator, reserved like a keyword.
DERIVATIVE = "d"
RESERVED: frozenset[str] = frozenset(KEYWORDS) | {DERIVATIVE}


@dataclass(frozen=True)
class Constant:
    name: str
    value: float
    doc: str


CONSTANTS: dict[str, Constant] = {
    "pi": Constant("pi", math.pi, "π, the ratio of a circle's circumference to its diameter (3.14159…)"),
    "e": Constant("e", math.e, "Euler's number, the base of the natural logarithm (2.71828…)"),
}


@dataclass(frozen=True)
class Function:
    name: str
    params: tuple[str, ...]
    doc: str

    @property
    def arity(self) -> int:
        return len(self.params)

    @property
    def signature(self) -> str:
        return f"{self.name}({', '.join(self.params)})"


def _fn(name: str, params: str, doc: str) -> tuple[str, Function]:
    return name, Function(name, tuple(params.split()), doc)


FUNCTIONS: dict[str, Function] = dict(
    [
        _fn("sin", "x", "Sine of x (radians)."),
        _fn("cos", "x", "Cosine of x (radians)."),
        _fn("tan", "x", "Tangent of x (radians)."),
        _fn("asin", "x", "Arc sine of x, in [-π/2, π/2]; x in [-1, 1]."),
        _fn("acos", "x", "Arc cosine of x, in [0, π]; x in [-1, 1]."),
        _fn("atan", "x", "Arc tangent of x, in (-π/2, π/2)."),
        _fn("sinh", "x", "Hyperbolic sine of x."),
        _fn("cosh", "x", "Hyperbolic cosine of x."),
        _fn("tanh", "x", "Hyperbolic tangent of x."),
        _fn("exp", "x", "e raised to the power x."),
        _fn("log", "x", "Natural logarithm of x; x > 0."),
        _fn("sqrt", "x", "Square root of x; x ≥ 0."),
        _fn("abs", "x", "Absolute value of x."),
        _fn("sign", "x", "Sign of x: -1, 0 or 1."),
        _fn("atan2", "y x", "Angle of the point (x, y) from the x axis, in (-π, π]."),
        _fn("pow", "x y", "x raised to the power y (same as x ^ y)."),
        _fn("hypot", "x y", "Euclidean norm sqrt(x² + y²), without overflow."),
        _fn("min", "x y", "The smaller of x and y."),
        _fn("max", "x y", "The larger of x and y."),
    ]
)
