"""Outline (model → sections → names, equations), folding ranges and state-index hints."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from ..document import Document
from ..model import Model
from ..syntax import Equation, Section
from .editor_lexer import T, tokens


class SymbolKind(StrEnum):
    MODEL = "model"
    PACKAGE = "package"
    SECTION = "section"
    ACTION = "ACTION"
    PARAM = "PARAM"
    CONST = "CONST"
    CONFIG = "CONFIG"
    VAR = "VAR"
    EQUATIONS = "equations"
    EQUATION = "equation"


@dataclass(frozen=True)
class OutlineNode:
    name: str
    kind: SymbolKind
    detail: str
    start: int  # absolute offsets of the whole construct
    end: int
    name_start: int  # … and of its name
    name_end: int
    children: tuple[OutlineNode, ...] = field(default=())


def outline(document: Document) -> list[OutlineNode]:
    return [model_node(document, m) for m in document.models]


def model_node(document: Document, model: Model) -> OutlineNode:
    text = document.text
    children: list[OutlineNode] = []
    equations: list[OutlineNode] = []
    for item in model.syntax.items:
        span = model.absolute(item.span)
        if isinstance(item, Section):
            kspan = model.absolute(item.keyword_span)
            if item.keyword == "PACKAGE":
                children.append(
                    OutlineNode(item.package or "PACKAGE", SymbolKind.PACKAGE, "PACKAGE", *_s(span), *_s(kspan))
                )
                continue
            names = tuple(
                OutlineNode(d.name, SymbolKind(d.kind.value), _decl_detail(model, d), *_s(model.absolute(d.span)) * 2)
                for d in item.decls
            )
            detail = f"{len(item.decls)} name{'s' if len(item.decls) != 1 else ''}"
            children.append(OutlineNode(item.keyword, SymbolKind.SECTION, detail, *_s(span), *_s(kspan), names))
        elif isinstance(item, Equation):
            tspan = model.absolute(item.target_span)
            rhs = " ".join(text[span.offset : span.end_offset].split("=", 1)[-1].rstrip(";").split())
            detail = rhs if len(rhs) <= 60 else rhs[:59] + "…"
            equations.append(OutlineNode(item.label, SymbolKind.EQUATION, detail, *_s(span), *_s(tspan)))
    if equations:
        children.append(
            OutlineNode(
                "equations",
                SymbolKind.EQUATIONS,
                f"{len(equations)}",
                equations[0].start,
                equations[-1].end,
                equations[0].start,
                equations[0].start,
                tuple(equations),
            )
        )
    span = model.absolute(model.span)
    name = model.absolute(model.syntax.name_span)
    detail = f"{len(model.configs)} configuration, {len(model.actions)} action"
    start = _doc_start(text, span.offset) if model.doc else span.offset
    return OutlineNode(
        model.name or "(unnamed)", SymbolKind.MODEL, detail, start, span.end_offset, *_s(name), tuple(children)
    )


def _decl_detail(model: Model, decl) -> str:
    if decl.kind.value == "CONFIG":
        return f"y[{model.state_index(decl.name)}]"
    if decl.value_text is not None:
        return f"= {decl.value_text}"
    return decl.kind.noun


def _s(span) -> tuple[int, int]:
    return span.offset, span.end_offset


def _doc_start(text: str, begin: int) -> int:
    j = begin
    while j > 0 and text[j - 1].isspace():
        j -= 1
    if text[j - 2 : j] == "*/":
        k = text.rfind("/**", 0, j - 2)
        if k >= 0:
            return k
    return begin


# -- folding ------------------------------------------------------------------------------------


class FoldKind(StrEnum):
    REGION = "region"
    COMMENT = "comment"


@dataclass(frozen=True)
class Fold:
    start: int  # absolute offsets; the LSP layer keeps the folds that span lines
    end: int
    kind: FoldKind


def folds(document: Document) -> list[Fold]:
    found: list[Fold] = []
    for model in document.models:
        span = model.absolute(model.span)
        found.append(Fold(span.offset, span.end_offset, FoldKind.REGION))
        for item in model.syntax.items:
            item_span = model.absolute(item.span)
            found.append(Fold(item_span.offset, item_span.end_offset, FoldKind.REGION))
    if "/*" in document.text:
        for tok in tokens(document.text):
            if tok.type is T.COMMENT and tok.text.startswith("/*"):
                found.append(Fold(tok.start, tok.end, FoldKind.COMMENT))
    return found


# -- inlay hints --------------------------------------------------------------------------------


def state_hints(document: Document, start: int = 0, end: int | None = None) -> list[tuple[int, str]]:
    """`y[i]` after each configuration variable's declaration: (absolute offset, label)."""
    end = len(document.text) if end is None else end
    hints = []
    for model in document.models:
        span = model.absolute(model.span)
        if span.end_offset < start or span.offset > end:
            continue
        for i, decl in enumerate(model.configs):
            at = model.absolute(decl.span).end_offset
            if start <= at <= end:
                hints.append((at, f"y[{i}]"))
    return hints
