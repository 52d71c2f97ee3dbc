"""The checked model (the IR every other layer reads) and its position index.

Spans inside a model are relative to `Model.origin` (the start of the line where the model begins),
so an unchanged model can be reused after edits elsewhere by moving its origin only.
`Model.absolute` and the index's queries turn them into document positions.
"""

from __future__ import annotations

import copy
import math
from bisect import bisect_right
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cached_property
from types import MappingProxyType
from typing import NamedTuple

from .builtins import Kind
from .diagnostics import Diagnostic
from .positions import Span
from .syntax import Decl, Equation, ModelSyntax, Section


class Role(StrEnum):
    DECLARATION = "declaration"
    USE = "use"  # a name read in an expression
    DERIVATIVE = "derivative"  # the name inside d(…) in an expression
    TARGET = "target"  # left side of `name = …;`
    DERIVATIVE_TARGET = "derivative-target"  # left side of `d(name) = …;`
    FUNCTION = "function"  # a function call's name
    CONSTANT = "constant"  # pi or e


class Occurrence(NamedTuple):
    name: str
    span: Span
    role: Role
    #: The equation this occurrence belongs to (None for declarations).
    equation: Equation | None = None


class Origin(NamedTuple):
    line: int = 0
    offset: int = 0


@dataclass(frozen=True)
class PositionIndex:
    """Every name occurrence of one model, sorted by position (relative spans)."""

    occurrences: tuple[Occurrence, ...]

    @cached_property
    def _starts(self) -> list[int]:
        return [o.span.offset for o in self.occurrences]

    @cached_property
    def _by_name(self) -> Mapping[str, tuple[Occurrence, ...]]:
        groups: dict[str, list[Occurrence]] = {}
        for occ in self.occurrences:
            groups.setdefault(occ.name, []).append(occ)
        return {name: tuple(occs) for name, occs in groups.items()}

    def at(self, offset: int) -> Occurrence | None:
        """The occurrence under a relative offset (a cursor right after a name counts too)."""
        i = bisect_right(self._starts, offset) - 1
        if i >= 0 and self.occurrences[i].span.contains(offset):
            return self.occurrences[i]
        return None

    def of(self, name: str) -> tuple[Occurrence, ...]:
        return self._by_name.get(name, ())


@dataclass(frozen=True)
class Model:
    syntax: ModelSyntax
    declarations: tuple[Decl, ...]
    equations: tuple[Equation, ...]
    #: First declaration of each declared name.
    symbols: Mapping[str, Decl]
    #: First equation of each target.
    equation_for: Mapping[str, Equation]
    #: Equations in an order in which each one's inputs are computed before it (text order if cyclic).
    order: tuple[Equation, ...]
    index: PositionIndex
    #: This model's diagnostics, spans relative to `origin` like every span here (use `absolute`);
    #: `Document.diagnostics` holds all of a document's, with document positions.
    diagnostics: tuple[Diagnostic, ...]
    origin: Origin = field(default=Origin())
    #: The model's text from the start of its line (what precedes it there blanked): the same
    #: wherever the model moves, so it is the model's identity for the caches (see `facts`).
    text: str = field(default="", repr=False, compare=False)

    # -- identity -------------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.syntax.name

    @property
    def doc(self) -> str | None:
        return self.syntax.doc

    @property
    def span(self) -> Span:
        return self.syntax.span

    @cached_property
    def package_section(self) -> Section | None:
        """The PACKAGE section that names the model's package (its span locates problems with it)."""
        for item in self.syntax.items:
            if isinstance(item, Section) and item.keyword == "PACKAGE" and item.package:
                return item
        return None

    @property
    def package(self) -> str | None:
        section = self.package_section
        return section.package if section is not None else None

    # -- declarations by kind, in declaration order ----------------------------------------------
    def of_kind(self, kind: Kind) -> tuple[Decl, ...]:
        return self._by_kind.get(kind, ())

    @cached_property
    def _by_kind(self) -> Mapping[Kind, tuple[Decl, ...]]:
        groups: dict[Kind, list[Decl]] = {}
        for decl in self.symbols.values():
            groups.setdefault(decl.kind, []).append(decl)
        return MappingProxyType({k: tuple(v) for k, v in groups.items()})

    @property
    def actions(self) -> tuple[Decl, ...]:
        return self.of_kind(Kind.ACTION)

    @property
    def params(self) -> tuple[Decl, ...]:
        return self.of_kind(Kind.PARAM)

    @property
    def constants(self) -> tuple[Decl, ...]:
        return self.of_kind(Kind.CONST)

    @property
    def configs(self) -> tuple[Decl, ...]:
        """The configuration vector: index i is `y[i]` in generated code."""
        return self.of_kind(Kind.CONFIG)

    @property
    def variables(self) -> tuple[Decl, ...]:
        return self.of_kind(Kind.VAR)

    # -- values, limits, angles (declaration order) ------------------------------------------------
    @property
    def param_defaults(self) -> tuple[float | None, ...]:
        """Each parameter's default value, None where it has none (or it cannot be computed)."""
        return tuple(p.default_value for p in self.params)

    @property
    def action_bounds(self) -> tuple[tuple[float, float], ...]:
        """Each action's (lower, upper) limits, ±inf where unbounded."""
        return tuple(_interval(a) for a in self.actions)

    @property
    def config_bounds(self) -> tuple[tuple[float, float], ...]:
        """Each configuration's (lower, upper) limits, ±inf where unbounded; a periodic one without
        limits wraps into [-pi, pi)."""
        return tuple(_interval(c) for c in self.configs)

    @property
    def periodic_configs(self) -> tuple[Decl, ...]:
        return tuple(c for c in self.configs if c.periodic)

    def state_index(self, name: str) -> int | None:
        for i, decl in enumerate(self.configs):
            if decl.name == name:
                return i
        return None

    def is_algebraic(self, config: str) -> bool:
        eq = self.equation_for.get(config)
        return eq is not None and not eq.derivative and self.symbols[config].kind is Kind.CONFIG

    @property
    def differential_configs(self) -> tuple[Decl, ...]:
        return tuple(c for c in self.configs if not self.is_algebraic(c.name))

    @property
    def algebraic_configs(self) -> tuple[Decl, ...]:
        return tuple(c for c in self.configs if self.is_algebraic(c.name))

    @property
    def has_errors(self) -> bool:
        return any(d.is_error for d in self.diagnostics)

    # -- positions --------------------------------------------------------------------------------
    def moved(self, origin: Origin) -> Model:
        """This model at another place in the document: a shallow copy (everything else, cached
        properties included, is shared), or itself when the place is the same."""
        if origin == self.origin:
            return self
        twin = copy.copy(self)
        object.__setattr__(twin, "origin", origin)
        return twin

    def absolute(self, span: Span) -> Span:
        return span.shifted(self.origin.line, self.origin.offset)

    def relative_offset(self, offset: int) -> int:
        return offset - self.origin.offset

    def occurrence_at(self, offset: int) -> Occurrence | None:
        """The name occurrence under an absolute document offset, with its span made absolute."""
        occ = self.index.at(offset - self.origin.offset)
        return None if occ is None else occ._replace(span=self.absolute(occ.span))

    def occurrences_of(self, name: str) -> list[Occurrence]:
        """Declaration and every use of `name`, absolute spans, in text order."""
        return [o._replace(span=self.absolute(o.span)) for o in self.index.of(name)]

    def contains(self, offset: int) -> bool:
        return self.absolute(self.span).contains(offset)


def _interval(decl: Decl) -> tuple[float, float]:
    found = decl.range
    return (-math.inf, math.inf) if found is None else found
