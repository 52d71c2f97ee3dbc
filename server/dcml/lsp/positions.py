"""Offsets in code points ↔ LSP positions in the negotiated encoding, and core facts → LSP types.

Lines are the core's (`language.lines.LineIndex`: they end at `\\n`, `\\r\\n` or `\\r`, as LSP's
do), so the server converts columns only: the core counts code points, LSP columns count UTF-16
code units unless the client negotiated UTF-8 or UTF-32. A `LineMap` per text version wraps the
text's line index and converts a column only on lines that are not pure ASCII.
"""

from __future__ import annotations

from bisect import bisect_right

from lsprotocol import types

from ..language import Diagnostic, Severity
from ..language.codes import UNUSED_CODES
from ..language.lines import LineIndex
from ..language.positions import Span

UTF8, UTF16, UTF32 = "utf-8", "utf-16", "utf-32"

_SEVERITY = {
    Severity.ERROR: types.DiagnosticSeverity.Error,
    Severity.WARNING: types.DiagnosticSeverity.Warning,
    Severity.INFO: types.DiagnosticSeverity.Information,
}


def code_units(text: str, encoding: str) -> int:
    """The length of `text` in the client's position encoding's code units (UTF-16, UTF-8 or UTF-32)."""
    if encoding == UTF16:
        return len(text.encode("utf-16-le", "surrogatepass")) // 2
    if encoding == UTF8:
        return len(text.encode("utf-8", "surrogatepass"))
    return len(text)


def _width(char: str, encoding: str) -> int:
    code = ord(char)
    if encoding == UTF16:
        return 2 if code > 0xFFFF else 1
    if encoding == UTF8:
        return 1 if code < 0x80 else 2 if code < 0x800 else 3 if code < 0x10000 else 4
    return 1


class LineMap:
    """The core's line index of one text, with its columns in one position encoding."""

    __slots__ = ("carriage_returns", "encoding", "index", "line_end", "starts", "text")

    def __init__(self, text: str, encoding: str = UTF16, index: LineIndex | None = None) -> None:
        self.text = text
        self.encoding = encoding
        self.index = LineIndex(text) if index is None else index
        self.starts = self.index.starts
        self.line_end = self.index.line_end  # offset of the end of a line's content (before its break)
        self.carriage_returns = index is None and "\r" in text

    def edited(self, start: int, end: int, new: str, text: str) -> LineMap:
        """The map of `text`, which is this map's text with the offsets [start, end) replaced by
        `new`: the line starts before the edit are kept and those after it shifted, instead of
        scanning the whole text again (on every keystroke in a 10,000-line document, on the event
        loop). A text with a `\r` is indexed anew: an edit beside one can make or break a `\r\n`."""
        if self.carriage_returns or "\r" in new:
            return LineMap(text, self.encoding)
        starts = self.starts
        kept, moved = bisect_right(starts, start), bisect_right(starts, end)  # starts in (start, end] go
        inserted = []
        i = new.find("\n")
        while i >= 0:
            inserted.append(start + i + 1)
            i = new.find("\n", i + 1)
        delta = len(new) - (end - start)
        after = starts[moved:] if delta == 0 else [s + delta for s in starts[moved:]]
        return LineMap(text, self.encoding, LineIndex.of_starts(text, starts[:kept] + inserted + after))

    @property
    def line_count(self) -> int:
        return len(self.starts)

    def position(self, offset: int) -> types.Position:
        line, column, offset = self.index.position(offset)
        if column and self.encoding != UTF32:
            start = self.starts[line]
            segment = self.text[start:offset]
            if not segment.isascii():
                column = code_units(segment, self.encoding)
        return types.Position(line=line, character=column)

    def range(self, start: int, end: int) -> types.Range:
        return types.Range(start=self.position(start), end=self.position(max(start, end)))

    def span_range(self, span: Span) -> types.Range:
        return self.range(span.offset, span.end_offset)

    def offset(self, position: types.Position) -> int:
        """The offset of a client position; out-of-range lines and columns are clamped (LSP: a
        column past the end of its line means the end of the line)."""
        line, wanted = position.line, max(0, position.character)
        if self.encoding == UTF32 or not 0 <= line < len(self.starts):
            return self.index.offset(line, wanted)
        start, end = self.starts[line], self.line_end(line)
        segment = self.text[start:end]
        if segment.isascii():
            return start + min(wanted, len(segment))
        units = 0
        for i, char in enumerate(segment):
            if units >= wanted:
                return start + i
            units += _width(char, self.encoding)
        return end

    def offsets(self, range_: types.Range) -> tuple[int, int]:
        a, b = self.offset(range_.start), self.offset(range_.end)
        return (a, b) if a <= b else (b, a)


def diagnostic(lines: LineMap, diag: Diagnostic, tags_supported: bool = True) -> types.Diagnostic:
    tags = [types.DiagnosticTag.Unnecessary] if tags_supported and diag.code in UNUSED_CODES else None
    return types.Diagnostic(
        range=lines.span_range(diag.span),
        message=diag.message,
        severity=_SEVERITY.get(diag.severity, types.DiagnosticSeverity.Error),
        code=diag.code,
        source="dcml",
        tags=tags,
        data=_json(diag.data) or None,
    )


def _json(value):
    """Diagnostic data as plain JSON values (tuples become lists, unknown objects strings)."""
    if isinstance(value, dict):
        return {str(k): _json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json(v) for v in value]
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)
