"""Tokens for editor services, from the core's lexer (so the grammar stays the one source of the
terminals), made tolerant of text being typed.

Completion and highlighting look at half-written text. The core lexer already skips stray
characters; here they become OTHER tokens, comments are kept (highlighting needs them), and an
unterminated block comment runs to the end of the text instead of lexing as `/` and `*`.
Keywords and the derivative operator `d` come out as NAME tokens; each token keeps its terminal
name in the grammar too (`terminal`: `SEMI`, `ACTION`, `DERIV`, …; OTHER for a stray character).
"""

from __future__ import annotations

from collections.abc import Iterator
from enum import StrEnum
from typing import NamedTuple

from ..builtins import KEYWORDS
from ..grammar import lexer as core_lexer


class T(StrEnum):
    COMMENT = "comment"
    NUMBER = "number"
    NAME = "name"
    PUNCT = "punct"
    OTHER = "other"


class Token(NamedTuple):
    type: T
    text: str
    start: int
    end: int
    terminal: str  # the grammar's terminal name, LINE_COMMENT or BLOCK_COMMENT, or OTHER

    @property
    def is_keyword(self) -> bool:
        return self.type is T.NAME and self.text in _KEYWORDS


_KEYWORDS = frozenset(KEYWORDS)
_NAMES = _KEYWORDS | {"NAME", "DERIV"}


def tokens(text: str, start: int = 0, end: int | None = None) -> Iterator[Token]:
    """Every token of `text[start:end]` in text order (white space skipped), offsets into `text`."""
    end = len(text) if end is None else end
    segment = text[start:end]
    comments: list = []
    found, stray = core_lexer().tokenize(segment, comments)
    out = [Token(_kind(t.type), t.value, start + t.start_pos, start + t.end_pos, t.type) for t in found]
    out += [Token(T.COMMENT, c.value, start + c.start_pos, start + c.end_pos, c.type) for c in comments]
    out += [Token(T.OTHER, segment[pos], start + pos, start + pos + 1, "OTHER") for pos, _, _ in stray]
    out.sort(key=lambda t: t.start)
    yield from _close_comments(out, text, end)


def _kind(terminal: str) -> T:
    if terminal in _NAMES:
        return T.NAME
    return T.NUMBER if terminal == "NUMBER" else T.PUNCT


def _close_comments(toks: list[Token], text: str, end: int) -> Iterator[Token]:
    """`/*` without its `*/` lexes as `/` then `*`: it is a comment to the end of the text."""
    for i, tok in enumerate(toks):
        if tok.text == "/" and i + 1 < len(toks) and toks[i + 1].text == "*" and toks[i + 1].start == tok.end:
            yield Token(T.COMMENT, text[tok.start : end], tok.start, end, "BLOCK_COMMENT")
            return
        yield tok


def code_tokens(text: str, start: int = 0, end: int | None = None) -> list[Token]:
    """The tokens of `text[start:end]` without comments."""
    return [t for t in tokens(text, start, end) if t.type is not T.COMMENT]


def comment_at(text: str, start: int, offset: int) -> bool:
    """True when `offset` lies inside a comment, scanning from `start` (a point outside any comment).

    The end of a `//` comment (before its newline) counts as inside it, and so does the end of an
    unterminated block comment."""
    last = None
    for tok in tokens(text, start, offset):
        last = tok
    if last is None or last.type is not T.COMMENT or last.end != offset:
        return False
    if last.text.startswith("//"):
        return True
    return not (len(last.text) >= 4 and last.text.endswith("*/"))


def word_at(text: str, offset: int) -> tuple[int, int] | None:
    """The name under `offset` (or ending at it), as (start, end), lexing a window of its line."""
    start = max(text.rfind("\n", 0, offset) + 1, offset - 256)
    end = text.find("\n", offset)
    end = min(len(text) if end < 0 else end, offset + 256)
    for tok in tokens(text, start, end):
        if tok.type is T.NAME and tok.start <= offset <= tok.end:
            return tok.start, tok.end
        if tok.start > offset:
            break
    return None
