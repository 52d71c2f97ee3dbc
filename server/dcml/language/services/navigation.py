"""Definition, references, highlights and rename over one document's position index."""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum

from ..builtins import CONSTANTS, FUNCTIONS, RESERVED
from ..document import Document
from ..model import Model, Role
from ..positions import Span
from .context import model_before
from .editor_lexer import comment_at, word_at

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_WRITES = frozenset({Role.DECLARATION, Role.TARGET, Role.DERIVATIVE_TARGET})


class Access(StrEnum):
    READ = "read"
    WRITE = "write"  # declaration or the target of an equation


@dataclass(frozen=True)
class Symbol:
    """A renameable thing under the cursor: a declared name, or a model's name."""

    model: Model
    name: str
    span: Span  # absolute span of the occurrence under the cursor
    is_model: bool = False

    def occurrences(self) -> list[tuple[Span, Access]]:
        if self.is_model:
            return [(self.model.absolute(self.model.syntax.name_span), Access.WRITE)]
        return [
            (o.span, Access.WRITE if o.role in _WRITES else Access.READ) for o in self.model.occurrences_of(self.name)
        ]


def symbol_at(document: Document, offset: int) -> Symbol | None:
    hit = document.occurrence_at(offset)
    if hit is not None:
        model, occ = hit
        if occ.role not in (Role.FUNCTION, Role.CONSTANT) and occ.name in model.symbols:
            return Symbol(model, occ.name, occ.span)
    model = document.model_at(offset)
    if model is not None and model.name:
        span = model.absolute(model.syntax.name_span)
        if span.contains(offset) and span.end_offset > span.offset:
            return Symbol(model, model.name, span, is_model=True)
    return None


def definition(document: Document, offset: int) -> Span | None:
    symbol = symbol_at(document, offset)
    if symbol is None:
        return None
    if symbol.is_model:
        return symbol.span
    return symbol.model.absolute(symbol.model.symbols[symbol.name].span)


def references(document: Document, offset: int, include_declaration: bool = True) -> list[Span]:
    symbol = symbol_at(document, offset)
    if symbol is None:
        return []
    if symbol.is_model or include_declaration:
        return [span for span, _ in symbol.occurrences()]
    return [o.span for o in symbol.model.occurrences_of(symbol.name) if o.role is not Role.DECLARATION]


def highlights(document: Document, offset: int) -> list[tuple[Span, Access]]:
    symbol = symbol_at(document, offset)
    return [] if symbol is None else symbol.occurrences()


# -- rename -----------------------------------------------------------------------------------


class RenameError(ValueError):
    """Why the thing under the cursor cannot be renamed (to that name); the message is for the user."""


def prepare_rename(document: Document, offset: int) -> Span | None:
    """The span to rename, None when there is nothing there; raises RenameError for a word that
    exists but cannot be renamed (a keyword, a built-in)."""
    symbol = symbol_at(document, offset)
    if symbol is not None:
        return symbol.span
    word = word_at(document.text, offset)
    if word is None:
        return None
    _, region, _ = model_before(document, word[0])
    if comment_at(document.text, region, word[0]):
        return None
    name = document.text[word[0] : word[1]]
    if name in RESERVED:
        raise RenameError(f"`{name}` is a keyword of DCML and cannot be renamed")
    if name in FUNCTIONS:
        raise RenameError(f"`{name}` is a built-in function and cannot be renamed")
    if name in CONSTANTS:
        raise RenameError(f"`{name}` is a predefined constant and cannot be renamed")
    model = document.model_at(offset)
    if model is not None and any(
        d.code == "DCML302" and model.absolute(d.span).offset == word[0] for d in model.diagnostics
    ):
        raise RenameError(f"`{name}` is not declared in model `{model.name}`: declare it before renaming it")
    return None


def rename(document: Document, offset: int, new_name: str) -> list[Span]:
    """The spans to replace with `new_name`; raises RenameError when the new name is invalid or
    collides with another name."""
    if prepare_rename(document, offset) is None:
        raise RenameError("there is nothing to rename here")
    symbol = symbol_at(document, offset)
    if symbol is None:
        raise RenameError("there is nothing to rename here")
    check_new_name(document, symbol, new_name)
    return [span for span, _ in symbol.occurrences()]


def check_new_name(document: Document, symbol: Symbol, new_name: str) -> None:
    if not _IDENTIFIER.fullmatch(new_name):
        raise RenameError(f"`{new_name}` is not a DCML name: use letters, digits and `_`, not starting with a digit")
    if new_name in RESERVED:
        raise RenameError(f"`{new_name}` is a keyword of DCML and cannot be used as a name")
    if symbol.is_model:
        if new_name != symbol.name and any(m.name == new_name for m in document.models):
            raise RenameError(f"the document already has a model named `{new_name}`")
        return
    if new_name in FUNCTIONS:
        raise RenameError(f"`{new_name}` is a built-in function; choose another name")
    if new_name in CONSTANTS:
        raise RenameError(f"`{new_name}` is a predefined constant; choose another name")
    model = symbol.model
    if new_name == symbol.name:
        return
    other = model.symbols.get(new_name)
    if other is not None:
        raise RenameError(f"`{new_name}` is already declared as {other.kind.noun} in model `{model.name}`")
    if any(d.code == "DCML302" and d.data.get("name") == new_name for d in model.diagnostics):
        raise RenameError(
            f"`{new_name}` is already used (undeclared) in model `{model.name}`; renaming would capture it"
        )
