"""Hover text (markdown) for names, functions, keywords and models."""

from __future__ import annotations

from dataclasses import dataclass

from ..builtins import CONSTANTS, FUNCTIONS, MODEL_KEYWORDS, Function, Kind
from ..document import Document
from ..model import Model, Role
from ..syntax import Decl
from .context import model_before
from .describe import uses
from .lexer import comment_at, word_at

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
DERIVATIVE_DOC = "`d(x)`: the time derivative of configuration variable `x`"


@dataclass(frozen=True)
class HoverText:
    markdown: str
    start: int  # absolute offsets of the word hovered
    end: int


def hover(document: Document, offset: int) -> HoverText | None:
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
            return HoverText(model_markdown(model), start, end)
    if name in KEYWORD_DOCS:
        return HoverText(f"**{name}** — {KEYWORD_DOCS[name]}", start, end)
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


def model_markdown(model: Model) -> str:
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
            names = ", ".join(f"`{d.name}`" + (" (algebraic)" if model.is_algebraic(d.name) else "") for d in decls)
        elif kind is Kind.CONST:
            names = ", ".join(f"`{d.name}` = {d.value_text}" for d in decls)
        else:
            names = ", ".join(f"`{d.name}`" for d in decls)
        rows.append(f"- {title} ({len(decls)}): {names}")
    differential = len(model.differential_configs)
    algebraic = len(model.algebraic_configs)
    rows.append(f"- equations: {len(model.equations)} ({differential} differential, {algebraic} algebraic)")
    parts.append("\n".join(rows))
    errors = sum(1 for d in model.diagnostics if d.is_error)
    warnings = len(model.diagnostics) - errors
    if errors or warnings:
        parts.append(f"{errors} error{'s' if errors != 1 else ''}, {warnings} warning{'s' if warnings != 1 else ''}")
    return "\n\n".join(parts)
