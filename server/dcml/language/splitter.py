"""Cutting a document into the text of its models, without parsing them.

Models are independent, so each one is parsed and checked on its own; that is what makes error
recovery local and re-analysis incremental. This scan only needs comments (so that a `BEGIN` in a
comment is no model), `BEGIN` and `END;`. The text is normalised (`lines.normalise`): every line
ends with `\\n`.
"""

from __future__ import annotations

import re
from bisect import bisect_right
from dataclasses import dataclass

from .diagnostics import Diagnostic
from .lines import LineIndex
from .quoting import quote
from .textdiff import common_ends

# Comments, `BEGIN`, and `END` with the `;` that closes a model (white space allowed between).
# Every alternative starts with one of `/`, `B`, `E`: the leading character class lets the regex
# engine skip the rest of the text quickly (the left word boundary is checked in code).
_SCAN = re.compile(
    r"[/BE](?:(?<=/)(?:/[^\n]*|\*.*?\*/|(?P<open>\*))|(?<=B)(?P<begin>EGIN)\b|(?<=E)(?P<end>ND)\b(?P<semi>\s*;)?)",
    re.S,
)
_WORD = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_")
_GAP = re.compile(r"(?:\s+|//[^\n]*|/\*.*?\*/)*", re.S)


@dataclass(frozen=True, slots=True)
class Chunk:
    start: int  # absolute offset of the model's first character (its doc comment or BEGIN)
    end: int  # absolute offset after its `END;` (or where it was cut off)
    line: int  # line of `start`
    line_start: int  # offset of the start of that line: the model's origin
    #: True when the model ends with its `END;`; otherwise where it ends depends on the text after it
    closed: bool = True

    def text(self, document: str) -> str:
        """The model's text from the start of its line; what precedes it on that line is blanked
        so that columns stay right and the text is the same wherever the model moves."""
        return " " * (self.start - self.line_start) + document[self.start : self.end]


def _follows_list_punctuation(text: str, pos: int) -> bool:
    """True when the keyword at `pos` follows `,` or `:` — a keyword misused as a name."""
    i = pos - 1
    while i >= 0 and text[i] in " \t\r\n":
        i -= 1
    return i >= 0 and text[i] in ",:"


def split(text: str) -> tuple[list[Chunk], list[Diagnostic]]:
    """Every model of `text`, and the problems found between models."""
    return _scan(text, 0, 0, None)


def resplit(
    old_text: str, old_chunks: list[Chunk], old_diagnostics: list[Diagnostic], text: str
) -> tuple[list[Chunk], list[Diagnostic]]:
    """`split(text)`, computed from the split of `old_text`: the scan restarts after the last model
    that ends before the first changed character, and stops as soon as it closes a model at a place
    that, in the unchanged tail, closed one before; the models after it are the old ones, moved."""
    prefix, suffix = common_ends(old_text, text)
    kept = bisect_right([c.end for c in old_chunks], prefix)
    while kept and not old_chunks[kept - 1].closed:
        kept -= 1
    restart, line = 0, 0
    if kept:
        last = old_chunks[kept - 1]
        restart, line = last.end, last.line + old_text.count("\n", last.start, last.end)
    delta = len(text) - len(old_text)
    tail = _Tail(old_text, old_chunks, old_diagnostics, kept, len(text) - suffix, delta)
    chunks, diagnostics = _scan(text, restart, line, tail)
    return old_chunks[:kept] + chunks, [d for d in old_diagnostics if d.span.end_offset <= restart] + diagnostics


class _Tail:
    """The unchanged end of the previous text, for `resplit` to take its models from."""

    def __init__(self, old_text, old_chunks, old_diagnostics, first, unchanged_from, delta) -> None:
        self.old_text = old_text
        self.old_chunks = old_chunks
        self.old_diagnostics = old_diagnostics
        self.ends = {c.end: i for i, c in enumerate(old_chunks) if i >= first and c.closed}
        self.unchanged_from = unchanged_from  # in the new text
        self.delta = delta

    def resumes_at(self, text: str, end: int) -> int | None:
        """The index of the old model closed at new offset `end`, if the texts agree from the start
        of its line on (so that columns, and the blanked line starts of chunk texts, agree too)."""
        if end < self.unchanged_from or text.rfind("\n", 0, end) < self.unchanged_from:
            return None
        return self.ends.get(end - self.delta)

    def moved(self, index: int, line: int) -> tuple[list[Chunk], list[Diagnostic]]:
        """The old models after `index` and the old problems after them, moved; `line` is the
        line (in the new text) where old model `index` ends."""
        closed = self.old_chunks[index]
        lines = line - (closed.line + self.old_text.count("\n", closed.start, closed.end))
        delta = self.delta
        chunks = [
            Chunk(c.start + delta, c.end + delta, c.line + lines, c.line_start + delta, c.closed)
            for c in self.old_chunks[index + 1 :]
        ]
        diagnostics = [d.shifted(lines, delta) for d in self.old_diagnostics if d.span.offset >= closed.end]
        return chunks, diagnostics


def _scan(text: str, begin: int, line: int, tail: _Tail | None) -> tuple[list[Chunk], list[Diagnostic]]:
    """Split `text` from offset `begin` (a place outside any model, on line `line`)."""
    chunks: list[Chunk] = []
    diagnostics: list[Diagnostic] = []
    lines: list[LineIndex] = []

    def line_index() -> LineIndex:  # built only when a problem needs line numbers
        if not lines:
            lines.append(LineIndex(text))
        return lines[0]

    counted = begin
    gap_start = begin

    def close(a: int, b: int, closed: bool) -> None:
        nonlocal line, counted, gap_start
        _check_gap(text, gap_start, a, diagnostics, line_index)
        line += text.count("\n", counted, a)
        counted = a
        chunks.append(Chunk(a, b, line, text.rfind("\n", 0, a) + 1, closed))
        gap_start = b

    start: int | None = None
    doc: tuple[int, int] | None = None
    limit = len(text)
    for m in _SCAN.finditer(text, begin):
        kw = "BEGIN" if m.group("begin") else "END" if m.group("end") else None
        if kw is not None and m.start() and text[m.start() - 1] in _WORD:
            continue  # inside a longer name, like `xBEGIN`
        if kw is None:
            if m.group("open"):
                diagnostics.append(
                    Diagnostic.make(
                        "DCML102",
                        "unterminated comment: this `/*` is never closed by `*/`, so the rest of the file is a comment",
                        line_index().span(m.start(), m.start() + 2),
                    )
                )
                limit = m.start()
                break
            if m.group().startswith("/**") and m.group() != "/**/":  # also after a model lacking `END;`
                doc = (m.start(), m.end())
            continue
        if _follows_list_punctuation(text, m.start()):
            pass  # a keyword misused as a name: the model's parser reports it
        elif kw == "BEGIN":
            first = m.start()
            if doc is not None and not text[doc[1] : first].strip():
                first = doc[0]  # the model's doc comment belongs to it
            if start is not None:  # the previous model has no `END;`: its parser says so
                close(start, first, False)
            start = first
        elif start is not None and m.group("semi"):
            close(start, m.end(), True)
            start = None
            index = tail.resumes_at(text, m.end()) if tail is not None else None
            if index is not None:
                end_line = line + text.count("\n", chunks[-1].start, chunks[-1].end)
                rest, problems = tail.moved(index, end_line)  # type: ignore[union-attr]
                return chunks + rest, diagnostics + problems
        doc = None
    if start is not None:
        close(start, limit, False)
    _check_gap(text, gap_start, limit, diagnostics, line_index)
    return chunks, diagnostics


def _check_gap(text: str, a: int, b: int, diagnostics: list[Diagnostic], lines) -> None:
    """Between models only white space and comments may stand."""
    if a >= b:
        return
    pos = _GAP.match(text, a, b).end()
    if pos >= b:
        return
    end = b
    while end > pos and text[end - 1].isspace():
        end -= 1
    diagnostics.append(
        Diagnostic.make(
            "DCML106",
            f"text outside a model: {quote(text[pos:end])}; {_outside_hint(text[pos:end])}",
            lines().span(pos, end),
        )
    )


_LOWER_BEGIN = re.compile(r"(?i:begin)\b[ \t]*([A-Za-z_][A-Za-z0-9_]*)?")


def _outside_hint(shown: str) -> str:
    """What to do about text outside a model, for the mistakes that put it there most often."""
    begin = _LOWER_BEGIN.match(shown)
    if begin is not None:
        return f"keywords are upper case: write `BEGIN {begin[1] or 'Name'}` to start a model"
    if shown.startswith("#"):
        return "comments in DCML start with `//` (or are written `/* … */`); write `//` instead of `#`"
    return "a model starts with `BEGIN Name` and ends with `END;`"
