"""Hover text (markdown) for names, functions, keywords and models."""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from ..builtins import CONSTANTS, FUNCTIONS, MODEL_KEYWORDS, Function, Kind
from ..codes import Severity
from ..document import Document
from ..facts import PENDING
from ..model import Model, Role
from ..syntax import Decl, Number, Unary
from .context import model_before
from .describe import keyword_offsets, uses
from .editor_lexer import comment_at, word_at

KEYWORD_DOCS = {
    "BEGIN": "starts a model: `BEGIN Name … END;`",
    "END": "ends a model: `END;`",
    "PACKAGE": "the package (namespace) of the generated code, e.g. `PACKAGE : robotics.models;`",
    "ACTION": "declares the actions u: the inputs of the model, in `setAction(double[])` order",
    "PARAM": "declares the parameters p: robot constants set once, in `setParameters(double[])` order",
    "CONST": "declares named numbers: `CONST : g = 9.81;`",
    "CONFIG": "declares the configuration variables: the state vector, `y[i]` in declaration order",
    "VAR": "declares temporary variables; each is defined by one equation `name = …;`",
}
#: The contextual keywords, where they are keywords (elsewhere they are names).
CONTEXTUAL_DOCS = {
    "periodic": "marks a configuration variable as an angle: its value wraps into [-π, π), or into the range "
    "given with `in [lo, hi)`; generated `project(y)` wraps it",
    "in": "gives limits, constant expressions: `v in [-1, 1]`; a periodic configuration's range is `[lo, hi)`",
}
DERIVATIVE_DOC = "`d(x)`: the time derivative of configuration variable `x`"


class ControlFacts(Protocol):
    """What the model hover shows of a model's control analysis (the analysis layer's result is
    plain data with these fields; this layer never imports it)."""

    summary: str
    constraints: Sequence[str]
    notes: Sequence[str]


#: Shown in a model's hover while its control analysis is still being computed.
ANALYSING = "control analysis: analysing…"

#: A model's control analysis for the hover: the result, `PENDING` while it is computed, the reason
#: it failed (a string), or None (not available: no analysis layer, switched off, a model with errors).
AnalysisOf = Callable[[Model], Any]


@dataclass(frozen=True)
class HoverText:
    markdown: str
    start: int  # absolute offsets of the word hovered
    end: int


def hover(document: Document, offset: int, analysis: AnalysisOf | None = None) -> HoverText | None:
    """The hover at `offset`; `analysis(model)` gives a model's control analysis for its hover
    (computed elsewhere: see `AnalysisOf`)."""
    text = document.text
    hit = document.occurrence_at(offset)
    if hit is not None:
        model, occ = hit
        span = occ.span
        if occ.role is Role.FUNCTION and occ.name in FUNCTIONS:
            return HoverText(function_markdown(FUNCTIONS[occ.name]), span.offset, span.end_offset)
        if occ.role is Role.CONSTANT and occ.name in CONSTANTS:
            return HoverText(_constant(occ.name), span.offset, span.end_offset)
        decl = model.symbols.get(occ.name)
        if decl is not None:
            return HoverText(name_markdown(document, model, decl), span.offset, span.end_offset)
    word = word_at(text, offset)
    if word is None:
        return None
    start, end = word
    model, region, inside = model_before(document, start)
    if comment_at(text, region, start):
        return None
    name = text[start:end]
    if inside and model is not None:
        name_span = model.absolute(model.syntax.name_span)
        if name in MODEL_KEYWORDS or (name_span.offset == start and name_span.end_offset == end):
            return HoverText(model_markdown(model, analysis(model) if analysis else None), start, end)
    if name in KEYWORD_DOCS:
        return HoverText(f"**{name}** — {KEYWORD_DOCS[name]}", start, end)
    if name in CONTEXTUAL_DOCS and model is not None and start in keyword_offsets(model):
        return HoverText(f"**{name}** — {CONTEXTUAL_DOCS[name]}", start, end)
    if name == "d" and text[end : end + 40].lstrip().startswith("("):
        return HoverText(DERIVATIVE_DOC, start, end)
    if name in FUNCTIONS:
        return HoverText(function_markdown(FUNCTIONS[name]), start, end)
    if name in CONSTANTS:
        return HoverText(_constant(name), start, end)
    return None


def function_markdown(fn: Function) -> str:
    return f"```dcml\n{fn.signature}\n```\nbuilt-in function · {fn.doc}"


def _constant(name: str) -> str:
    c = CONSTANTS[name]
    return f"**predefined constant** `{name}` = {c.value!r}\n\n{c.doc}"


def _code(document: Document, model: Model, span) -> str:
    span = model.absolute(span)
    return " ".join(document.text[span.offset : span.end_offset].split())


def name_markdown(document: Document, model: Model, decl: Decl) -> str:
    head = f"**{decl.kind.noun}** `{decl.name}`"
    if decl.kind is Kind.CONFIG:
        algebraic = model.is_algebraic(decl.name)
        head += f" · state `y[{model.state_index(decl.name)}]` · {'algebraic' if algebraic else 'differential'}"
    elif decl.kind is Kind.CONST and decl.value_text is not None:
        head += f" = {decl.value_text}"
    parts = [head + f" · model `{model.name}`"]
    if decl.doc:
        parts.append(decl.doc)
    values = _values(document, model, decl)
    if values:
        parts.append(values)
    eq = model.equation_for.get(decl.name)
    if eq is not None and decl.kind in (Kind.CONFIG, Kind.VAR):
        parts.append(f"```dcml\n{_code(document, model, eq.span)}\n```")
        if decl.kind is Kind.CONFIG and not eq.derivative:
            parts.append("Its derivative is the chain rule of this equation.")
    elif decl.kind in (Kind.CONFIG, Kind.VAR):
        parts.append("*no equation yet*")
    line = model.absolute(decl.span).line + 1
    count = uses(model, decl.name)
    used = "never used" if not count else f"used {count} time{'s' if count != 1 else ''}"
    parts.append(f"declared in `{decl.kind.value}` on line {line} · {used}")
    return "\n\n".join(parts)


def _values(document: Document, model: Model, decl: Decl) -> str:
    """The default, the limits and the periodic range of a declaration, one list item each; a default
    or limit written as an expression shows its folded value too."""
    lines = []
    if decl.default is not None:
        lines.append(
            f"default `{_code(document, model, decl.default.span)}`{_folded(decl.default, decl.default_value)}"
        )
    bounds = decl.bounds
    if bounds is not None:
        close = ")" if bounds.upper_open else "]"
        lo, hi = _code(document, model, bounds.lower.span), _code(document, model, bounds.upper.span)
        line = f"limits `[{lo}, {hi}{close}`"
        if not _plain(bounds.lower) or not _plain(bounds.upper):
            shown = [_number(v) for v in (bounds.lower_value, bounds.upper_value)]
            if None not in shown:
                line += f" = [{shown[0]}, {shown[1]}{close}"
        if model.is_algebraic(decl.name):
            line += " · a validity constraint (its equation must keep it there)"
        lines.append(line)
    if decl.periodic:
        if bounds is None:
            lines.append("periodic: wraps into [-π, π)")
        elif (span := decl.range) is not None:
            lines.append(f"periodic: wraps into [{_number(span[0])}, {_number(span[1])})")
        else:
            lines.append("periodic")
    return "\n".join(f"- {line}" for line in lines)


def _default_mark(decl: Decl) -> str:
    return "" if decl.default_value is None else f" = {_number(decl.default_value)}"


def _range_mark(decl: Decl) -> str:
    span = decl.range
    return "" if span is None else f" in [{_number(span[0])}, {_number(span[1])}]"


def _config_marks(model: Model, decl: Decl) -> str:
    marks = [m for m, on in (("algebraic", model.is_algebraic(decl.name)), ("periodic", decl.periodic)) if on]
    return f" ({', '.join(marks)})" if marks else ""


def _plain(expr) -> bool:
    """A number as written (a sign included): its folded value says nothing more."""
    while isinstance(expr, Unary):
        expr = expr.operand
    return isinstance(expr, Number)


def _folded(expr, value: float | None) -> str:
    if _plain(expr):
        return ""
    return f" = {_number(value)}" if value is not None else " (not computable)"


def _number(value: float | None) -> str | None:
    if value is None:
        return None
    return f"{value:.10g}"


def model_markdown(model: Model, analysis: ControlFacts | Any = None) -> str:
    head = f"**model** `{model.name}`"
    if model.package:
        head += f" · package `{model.package}`"
    parts = [head]
    if model.doc:
        parts.append(model.doc)
    rows = []
    for kind, title in (
        (Kind.ACTION, "actions u"),
        (Kind.PARAM, "parameters p"),
        (Kind.CONST, "constants"),
        (Kind.CONFIG, "configuration y"),
        (Kind.VAR, "variables"),
    ):
        decls = model.of_kind(kind)
        if not decls:
            continue
        if kind is Kind.CONFIG:
            names = ", ".join(f"`{d.name}`" + _config_marks(model, d) for d in decls)
        elif kind is Kind.CONST:
            names = ", ".join(f"`{d.name}` = {d.value_text}" for d in decls)
        elif kind is Kind.PARAM:
            names = ", ".join(f"`{d.name}`" + _default_mark(d) for d in decls)
        elif kind is Kind.ACTION:
            names = ", ".join(f"`{d.name}`" + _range_mark(d) for d in decls)
        else:
            names = ", ".join(f"`{d.name}`" for d in decls)
        rows.append(f"- {title} ({len(decls)}): {names}")
    differential = len(model.differential_configs)
    algebraic = len(model.algebraic_configs)
    rows.append(f"- equations: {len(model.equations)} ({differential} differential, {algebraic} algebraic)")
    parts.append("\n".join(rows))
    if model.diagnostics:
        parts.append(severity_counts(model.diagnostics))
    parts += control_markdown(analysis)
    return "\n\n".join(parts)


def severity_counts(diagnostics) -> str:
    """ "1 error, 2 warnings, 1 info": counted by severity, as the diagnostics are shown (an info is
    not a warning); a severity with none is left out."""
    counts = Counter(d.severity for d in diagnostics)
    names = ((Severity.ERROR, "error"), (Severity.WARNING, "warning"), (Severity.INFO, "info"))
    return ", ".join(f"{counts[s]} {name}{'s' if counts[s] != 1 else ''}" for s, name in names if counts[s])


def control_markdown(analysis: ControlFacts | Any) -> list[str]:
    """The hover's paragraphs about a model's control analysis: its one-line summary, the velocity
    constraints as DCML equations, and its notes; "analysing…" while it is `PENDING`, or why it
    failed."""
    if analysis is None:
        return []
    if analysis is PENDING:
        return [f"*{ANALYSING}*"]
    if isinstance(analysis, str):  # why it could not be analysed
        return [f"*control analysis failed: {analysis}*"]
    parts = [f"**control** · {analysis.summary}"]
    constraints = tuple(getattr(analysis, "constraints", ()))
    if constraints:
        title = "velocity constraint" if len(constraints) == 1 else "velocity constraints"
        parts.append(f"{title}:\n```dcml\n" + "\n".join(constraints) + "\n```")
    notes = tuple(getattr(analysis, "notes", ()))
    if notes:
        parts.append("\n".join(f"- {note}" for note in notes))
    return parts
