"""Source positions: 0-based line and column (in code points) plus the offset into the text.

Inside a model every position is relative to the model's *origin* (the start of the line on which
the model begins), so that a model's analysis can be reused unchanged when text above it moves;
``Span.shifted`` turns a relative span into an absolute one.
"""

from __future__ import annotations

from typing import NamedTuple


class Position(NamedTuple):
    line: int
    column: int
    offset: int


class Span(NamedTuple):
    """A half-open range [start, end) with line, column and offset of both ends."""

    line: int
    column: int
    offset: int
    end_line: int
    end_column: int
    end_offset: int

    @property
    def start(self) -> Position:
        return Position(self.line, self.column, self.offset)

    @property
    def end(self) -> Position:
        return Position(self.end_line, self.end_column, self.end_offset)

    def shifted(self, lines: int, offset: int) -> Span:
        if not lines and not offset:
            return self
        return Span(
            self.line + lines,
            self.column,
            self.offset + offset,
            self.end_line + lines,
            self.end_column,
            self.end_offset + offset,
        )

    def contains(self, offset: int) -> bool:
        """True when `offset` lies inside the span or touches its end (a cursor after a name)."""
        return self.offset <= offset <= self.end_offset

    def to(self, other: Span) -> Span:
        """The span from the start of this one to the end of `other`."""
        return Span(self.line, self.column, self.offset, other.end_line, other.end_column, other.end_offset)


def token_span(token) -> Span:  # a lark Token; untyped to keep lark out of this module's API
    return Span(
        token.line - 1,
        token.column - 1,
        token.start_pos,
        token.end_line - 1,
        token.end_column - 1,
        token.end_pos,
    )
