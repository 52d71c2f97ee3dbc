"""Printing a step program (`dcml.codegen.steps`) for two families of targets.

`loops`: C, C++ and Java — statements over fixed-size arrays, one loop nest per operation;
the backend says how a variable is declared and indexed and how a kernel is called. `arrays`:
NumPy, CasADi and scalar Python — one whole-array expression per operation; the backend says how
a linear combination, a matrix product and a kernel call look. Sensitivity operations are grouped
under the backend's guard (`if (sensitivities) {…}`), or printed as they are without one. A linear
combination h Σ c·t is written in one order everywhere (`weighted`), so every target's step, and the
native runtime's, gives the same bits.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from fractions import Fraction

from .steps import IDENTITY, Call, Combine, Operation, Program, Project, Shape, rows_cols


def coefficient(c: Fraction) -> str | None:
    """The literal of a stage coefficient, None for 1 (no product is written)."""
    from ..symbolic.printing import double  # SymPy only once code is generated

    return None if c == 1 else double(float(c))


def scaled(terms: tuple[tuple[str, Fraction], ...], h: str = "h") -> tuple[str, list[tuple[str | None, list[str]]]]:
    """h Σ c·t as a scale and groups: the coefficients over their common denominator D, the scale
    `(h / D)` (`h` when D is 1), and runs of equal numerators, each (its literal, None for 1; its
    terms). RK4's update is then (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4): the classical order of
    operations, which every target and the native runtime share to the bit."""
    denominator = math.lcm(*(c.denominator for _, c in terms))
    groups: list[tuple[Fraction, list[str]]] = []
    for t, c in terms:
        numerator = c * denominator
        if groups and groups[-1][0] == numerator:
            groups[-1][1].append(t)
        else:
            groups.append((numerator, [t]))
    scale = h if denominator == 1 else f"({h} / {coefficient(Fraction(denominator))})"
    return scale, [(coefficient(c), names) for c, names in groups]


def stage_time(offset: Fraction, t: str = "t", h: str = "h") -> str:
    """The time of a stage offset by `offset` h (`steps.fixed`)."""
    return t if offset == 0 else f"{t} + {h}" if offset == 1 else f"{t} + {coefficient(offset)} * {h}"


def weighted(terms: tuple[tuple[str, Fraction], ...], h: str = "h", element: Callable[[str], str] = str) -> str:
    """The expression h Σ c·t of `scaled`, each term read by `element`."""
    scale, groups = scaled(terms, h)
    parts = []
    for c, names in groups:
        total = " + ".join(element(t) for t in names)
        if len(names) > 1 and (c is not None or len(groups) > 1):
            total = f"({total})"
        parts.append(total if c is None else f"{c} * {total}")
    total = " + ".join(parts)
    alone = len(groups) == 1 and len(groups[0][1]) == 1 and groups[0][0] is None
    return f"{scale} * {total}" if alone else f"{scale} * ({total})"


def _guarded(program: Program, printed: Callable[[Operation], list[str]], guard: Callable[[list[str]], list[str]]):
    """Each operation printed, runs of sensitivity operations inside one `guard`."""
    out: list[str] = []
    run: list[str] = []
    for op in program.operations:
        if op.sensitivity:
            run += printed(op)
            continue
        if run:
            out += guard(run)
            run = []
        out += printed(op)
    if run:
        out += guard(run)
    return out


@dataclass(frozen=True)
class Loops:
    """A C-family target: `element(name, shape, i, j)` reads an element of a variable by its
    target name (j None for a vector); `calls[kernel]` and `project` are statement templates
    (`{at}`, `{out}`, `{var}`); `names` renames the program's variables (its results, say).
    Sensitivity statements run under `if (sensitivities) {…}`."""

    n: int
    m: int
    element: Callable[[str, Shape, str, str | None], str]
    calls: Mapping[str, str]
    project: str
    names: Mapping[str, str]
    h: str = "h"

    def name(self, var: str) -> str:
        return self.names.get(var, var)

    def at(self, var: str, shape: Shape, i: str, j: str | None) -> str:
        return self.element(self.name(var), shape, i, j)

    def body(self, program: Program) -> list[str]:
        return _guarded(program, self._op, lambda block: ["if (sensitivities) {", *("    " + b for b in block), "}"])

    def _loop(self, var: str, bound: int) -> str:
        return f"for (int {var} = 0; {var} < {bound}; {var}++)"

    def _op(self, op: Operation) -> list[str]:
        if isinstance(op, Call):
            return [self.calls[op.kernel].format(at=self.name(op.at), out=self.name(op.out))]
        if isinstance(op, Project):
            return [self.project.format(var=self.name(op.var))]
        rows, cols = rows_cols(op.shape, self.n, self.m)
        vector = op.shape is Shape.VECTOR
        j = None if vector else "j"
        nest = [self._loop("i", rows)] + ([] if vector else [f"    {self._loop('j', cols)}"])
        pad = "    " * len(nest)
        if isinstance(op, Combine):
            terms = weighted(op.terms, self.h, lambda t: self.at(t, op.shape, "i", j))
            base = {None: "", IDENTITY: "(i == j ? 1.0 : 0.0) + "}.get(op.base)
            if base is None:
                base = f"{self.at(op.base, op.shape, 'i', j)} + "
            return [*nest, f"{pad}{self.at(op.out, op.shape, 'i', j)} = {base}{terms};"]
        plus = self.at(op.plus, op.shape, "i", "j") if op.plus else "0.0"
        return [
            *nest,
            f"{pad}{{",
            f"{pad}    double s = {plus};",
            f"{pad}    {self._loop('l', self.n)}",
            f"{pad}        s += {self.at(op.left, Shape.STATE, 'i', 'l')} * {self.at(op.right, op.shape, 'l', 'j')};",
            f"{pad}    {self.at(op.out, op.shape, 'i', 'j')} = s;",
            f"{pad}}}",
        ]


@dataclass(frozen=True)
class Arrays:
    """A whole-array target: `combine(base, terms)` is the expression base + h Σ c·t (base None:
    zero, `IDENTITY`: the identity of the shape given), `product(left, right)` the matrix product,
    `call(op)` a kernel's value; `guard` wraps sensitivity statements."""

    combine: Callable[[str | None, tuple[tuple[str, Fraction], ...], Shape], str]
    product: Callable[[str, str], str]
    call: Callable[[Call], str]
    project: Callable[[str], str]
    guard: Callable[[list[str]], list[str]]

    def body(self, program: Program) -> list[str]:
        return _guarded(program, self._op, self.guard)

    def _op(self, op: Operation) -> list[str]:
        if isinstance(op, Call):
            return [f"{op.out} = {self.call(op)}"]
        if isinstance(op, Project):
            return [f"{op.var} = {self.project(op.var)}"]
        if isinstance(op, Combine):
            return [f"{op.out} = {self.combine(op.base, op.terms, op.shape)}"]
        value = self.product(op.left, op.right)
        return [f"{op.out} = {op.plus + ' + ' if op.plus else ''}{value}"]


def linear(base: str | None, terms: tuple[tuple[str, Fraction], ...], h: str = "h") -> str:
    """base + h Σ c·t with operators (NumPy, CasADi), in the order of `weighted`."""
    return f"{base + ' + ' if base else ''}{weighted(terms, h)}"
