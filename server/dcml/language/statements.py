"""Where a model's statements begin and end: the one rule that error recovery, the formatter and
the editor services (completion, signature help) cut a model's tokens by.

A statement ends with `;`. `BEGIN Name` is a statement without one (a `BEGIN` not followed by a
name is a statement by itself). A section keyword, `END` or `BEGIN` starts a new statement even
when the `;` before it is missing, except right after `:` or `,`: there it is a keyword misused as
a name, which the parser reports (but a `,` inside the brackets of limits, `in [lo,`, separates
two numbers, not two names: a keyword after it starts a new statement). Tokens are given by their
terminal names in the grammar (`SEMI`, `NAME`, `ACTION`, …); comments are not statements' tokens
and are not given.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import TypeVar

from .builtins import MODEL_KEYWORDS, SECTION_KEYWORDS

#: Tokens at which a new statement starts even when the previous one lacks its `;`.
STARTS: frozenset[str] = SECTION_KEYWORDS | frozenset(MODEL_KEYWORDS)
#: After these, a keyword is a name being listed, not the start of a statement.
LIST_PUNCTUATION: frozenset[str] = frozenset({"COMMA", "COLON"})

_BRACKETS = frozenset({"LSQB", "RSQB", "LPAR", "RPAR"})

Tok = TypeVar("Tok")


class Cutter:
    """The rule, fed one token at a time (for callers that read tokens as a stream)."""

    __slots__ = ("_brackets", "_header", "_last")

    def __init__(self) -> None:
        self._last: str | None = None  # the last token of the open statement; None: none is open
        self._header = False  # the open statement is a `BEGIN` still waiting for its name
        self._brackets: list[str] = []  # the open `[` and `(` of the open statement

    def take(self, terminal: str) -> tuple[bool, bool]:
        """Take the next token: (whether a new statement starts at it although the open one has
        no `;`, whether the statement ends with it)."""
        last = self._last
        if last is None:
            cut = False
        elif self._header:
            cut = terminal != "NAME"
        else:
            cut = terminal in STARTS and (last not in LIST_PUNCTUATION or "LSQB" in self._brackets)
        if cut:
            self._brackets.clear()
        if terminal in _BRACKETS:
            self._track(terminal)
        if last is None or cut:  # the token starts a statement
            ends = terminal == "SEMI"
            self._header = terminal == "BEGIN"
        else:
            ends = terminal == "SEMI" or self._header  # `BEGIN Name`
            self._header = False
        self._last = None if ends else terminal
        if ends:
            self._brackets.clear()
        return cut, ends

    def _track(self, terminal: str) -> None:
        brackets = self._brackets
        if terminal in ("LSQB", "LPAR"):
            brackets.append(terminal)
        elif brackets:
            brackets.pop()  # `]`, or `)`: it closes a `(` or the `[` of a half-open interval


def split(tokens: Iterable[Tok], terminal: Callable[[Tok], str]) -> tuple[list[list[Tok]], list[Tok]]:
    """The complete statements of `tokens`, and the statement left open at their end (empty when
    the last one is complete); `terminal(token)` is its terminal name."""
    cutter = Cutter()
    take = cutter.take
    done: list[list[Tok]] = []
    current: list[Tok] = []
    for tok in tokens:
        cut, ends = take(terminal(tok))
        if cut:
            done.append(current)
            current = []
        current.append(tok)
        if ends:
            done.append(current)
            current = []
    return done, current
