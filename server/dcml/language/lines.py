"""The one line index: where lines start, and offset ↔ (line, column) in code points.

Lines end at `\\n`, `\\r\\n` or a lone `\\r`, as LSP counts them (and as editors show them).
The core reads a text once through `normalise`, which turns each lone `\\r` into `\\n`: the
length and every offset stay the same, so the lexer's and the splitter's counting of `\\n`, a
`//` comment's end and this index agree with the editor on every line. `\\r\\n` is kept (its
`\\r` is white space at the end of a line). As in rust-analyzer's `LineIndex`, a text's index
is the offsets of its line starts, and an offset's line is found by bisection; columns are code
points here, and only the language server converts them (to UTF-16 or UTF-8, `lsp/positions.py`).
"""

from __future__ import annotations

import re
from bisect import bisect_right

from .positions import Position, Span

_LONE_CR = re.compile(r"\r(?!\n)")
_BREAK = re.compile(r"\r\n|\r|\n")


def normalise(text: str) -> str:
    """`text` with each lone `\\r` read as `\\n` (same length, same offsets); the text itself
    when it has none (no copy)."""
    crs = text.count("\r")
    if not crs or crs == text.count("\r\n"):
        return text
    return _LONE_CR.sub("\n", text)


def ending(text: str) -> str:
    """`\\r\\n` when every `\\n` of `text` follows a `\\r`, `\\r` when every line ends in a lone
    `\\r`, else `\\n`: the line break a rewritten text keeps."""
    crlfs = text.count("\r\n")
    if crlfs and crlfs == text.count("\n"):
        return "\r\n"
    return "\r" if "\r" in text and "\n" not in text else "\n"


def line_starts(text: str) -> list[int]:
    """The offset of the first character of every line (the first is 0)."""
    if "\r" in text:
        return [0, *(m.end() for m in _BREAK.finditer(text))]
    starts = [0]
    find = text.find
    i = find("\n")
    while i >= 0:
        starts.append(i + 1)
        i = find("\n", i + 1)
    return starts


class LineIndex:
    """Lines of one text: offsets of their starts; positions in code points."""

    __slots__ = ("starts", "text")

    def __init__(self, text: str) -> None:
        self.text = text
        self.starts = line_starts(text)

    @classmethod
    def of_starts(cls, text: str, starts: list[int]) -> LineIndex:
        """The index of `text` from its line starts, known already (the caller vouches for them)."""
        index = cls.__new__(cls)
        index.text, index.starts = text, starts
        return index

    @property
    def line_count(self) -> int:
        return len(self.starts)

    def line(self, offset: int) -> int:
        """The line holding `offset` (clamped to the text)."""
        return bisect_right(self.starts, max(0, min(offset, len(self.text)))) - 1

    def line_end(self, line: int) -> int:
        """Offset of the end of a line's content (before its line break)."""
        if line + 1 >= len(self.starts):
            return len(self.text)
        end = self.starts[line + 1]
        text = self.text
        if text[end - 1] == "\n":
            end -= 1
        if end > self.starts[line] and text[end - 1] == "\r":
            end -= 1
        return end

    def position(self, offset: int) -> Position:
        offset = max(0, min(offset, len(self.text)))
        line = bisect_right(self.starts, offset) - 1
        return Position(line, offset - self.starts[line], offset)

    def span(self, start: int, end: int) -> Span:
        a = self.position(start)
        b = self.position(end)
        return Span(a.line, a.column, a.offset, b.line, b.column, b.offset)

    def offset(self, line: int, column: int) -> int:
        """The offset of (line, column); a line or column out of range is clamped (a column past
        the end of its line means the end of the line, as in LSP)."""
        if line < 0:
            return 0
        if line >= len(self.starts):
            return len(self.text)
        start = self.starts[line]
        return start + max(0, min(column, self.line_end(line) - start))
