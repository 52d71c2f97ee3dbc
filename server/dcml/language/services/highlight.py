"""Semantic highlighting: each token's kind from the checked model (what a name *is*, not how it looks)."""

from __future__ import annotations

from enum import IntEnum, IntFlag

from .. import facts
from ..builtins import KEYWORDS, Kind
from ..document import Document
from ..model import Role
from .describe import keyword_offsets
from .editor_lexer import T, tokens


class TokenType(IntEnum):
    ACTION = 0
    PARAMETER = 1
    CONSTANT = 2
    CONFIGURATION = 3
    VARIABLE = 4
    FUNCTION = 5
    KEYWORD = 6
    NUMBER = 7
    COMMENT = 8


class Modifier(IntFlag):
    DECLARATION = 1
    READONLY = 2
    DEFAULT_LIBRARY = 4


TOKEN_TYPES: tuple[str, ...] = tuple(t.name.lower() for t in TokenType)
TOKEN_MODIFIERS: tuple[str, ...] = ("declaration", "readonly", "defaultLibrary")

_BY_KIND = {
    Kind.ACTION: TokenType.ACTION,
    Kind.PARAM: TokenType.PARAMETER,
    Kind.CONST: TokenType.CONSTANT,
    Kind.CONFIG: TokenType.CONFIGURATION,
    Kind.VAR: TokenType.VARIABLE,
}
_KEYWORDS = frozenset(KEYWORDS)


Found = tuple[int, int, int, int]  # (offset, length, token type, modifier bits)
_CACHE_LIMIT = 8192

#: A model's stage (see `facts`): its tokens by (where lexing starts relative to its origin, the
#: text lexed), for callers that bring no cache of their own.
HIGHLIGHTED = facts.register("highlighted", lambda model: {})


def semantic_tokens(document: Document, start: int = 0, end: int | None = None, cache=None) -> list[Found]:
    """(offset, length, token type, modifier bits) of every classified token in [start, end).

    Each model's tokens are cached by its text, so after an edit only the edited model is lexed
    again; the text between models (comments, stray words) is lexed as it comes. `cache` (a
    mapping with `get`, item assignment, `len` and `clear`) replaces the models' "highlighted"
    stage in the shared cache of facts, so that a long-lived caller can keep one per document and
    bound it."""
    text = document.text
    end = len(text) if end is None else min(end, len(text))
    out: list[Found] = []
    done = 0  # where the previous model's text ended
    for model in document.models:
        region = max(model.origin.offset, done)
        model_end = model.absolute(model.span).end_offset
        if model_end < start:
            done = model_end
            continue
        if region >= end:
            break
        out += _plain(text, max(done, start), min(region, end))
        for tok in _model_tokens(model, text, region, model_end, cache):
            if start <= tok[0] < end:
                out.append(tok)
        done = model_end
    out += _plain(text, max(done, start), end)
    return out


def _model_tokens(model, text: str, region: int, end: int, cache) -> list[Found]:
    key = (region - model.origin.offset, text[region:end])
    if cache is None:
        cache = facts.get(model, HIGHLIGHTED)
    cached = cache.get(key)
    if cached is None:
        cached = [(o - region, n, k, m) for o, n, k, m in _classified(text, region, end, model)]
        if len(cache) >= _CACHE_LIMIT:
            cache.clear()
        cache[key] = cached
    return [(o + region, n, k, m) for o, n, k, m in cached]


def _plain(text: str, start: int, end: int) -> list[Found]:
    return list(_classified(text, start, end, None)) if start < end else []


def _classified(text: str, start: int, end: int, model) -> list[Found]:
    out: list[Found] = []
    append = out.append
    contextual = keyword_offsets(model) if model is not None else frozenset()
    for tok in tokens(text, start, end):
        kind = tok.type
        if kind is T.COMMENT:
            append((tok.start, tok.end - tok.start, TokenType.COMMENT, 0))
        elif kind is T.NUMBER:
            append((tok.start, tok.end - tok.start, TokenType.NUMBER, 0))
        elif kind is T.NAME:
            word = tok.text
            if word in _KEYWORDS:
                append((tok.start, len(word), TokenType.KEYWORD, 0))
            elif word == "d" and _opens(text, tok.end):
                append((tok.start, 1, TokenType.KEYWORD, 0))
            elif tok.start in contextual:
                append((tok.start, len(word), TokenType.KEYWORD, 0))
            elif model is not None:
                found = _classify(model, tok.start, word)
                if found is not None:
                    append((tok.start, len(word), *found))
    return out


def _opens(text: str, pos: int) -> bool:
    while pos < len(text) and text[pos] in " \t\r\n":
        pos += 1
    return text.startswith("(", pos)


def _classify(model, offset: int, word: str) -> tuple[int, int] | None:
    occ = model.index.at(offset - model.origin.offset)
    if occ is None or occ.name != word or occ.span.offset != offset - model.origin.offset:
        return None
    if occ.role is Role.FUNCTION:
        return TokenType.FUNCTION, Modifier.DEFAULT_LIBRARY
    if occ.role is Role.CONSTANT:
        return TokenType.CONSTANT, Modifier.READONLY | Modifier.DEFAULT_LIBRARY
    decl = model.symbols.get(word)
    if decl is None:
        return None
    modifiers = Modifier.DECLARATION if occ.role is Role.DECLARATION else 0
    if decl.kind is Kind.CONST:
        modifiers |= Modifier.READONLY
    return _BY_KIND[decl.kind], int(modifiers)
