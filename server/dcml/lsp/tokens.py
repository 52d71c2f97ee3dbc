"""Semantic tokens: full, delta (against one of the last few results) and range, computed on a
worker thread from a snapshot of the document (see `server.offloaded`)."""

from __future__ import annotations

import itertools

from lsprotocol import types

from ..language.services.highlight import TOKEN_MODIFIERS, TOKEN_TYPES, semantic_tokens
from ..language.textdiff import common_ends
from .documents import Snapshot
from .positions import UTF32, LineMap, code_units
from .server import Background, Cancelled, DcmlServer, never, offloaded

LEGEND = types.SemanticTokensLegend(token_types=list(TOKEN_TYPES), token_modifiers=list(TOKEN_MODIFIERS))
_ids = itertools.count(1)


def encode(lines: LineMap, found: list[tuple[int, int, int, int]], multiline: bool = False) -> list[int]:
    """LSP's relative encoding. Columns are converted incrementally along each line, so a long
    non-ASCII line costs linear time; tokens across lines are split unless the client takes them."""
    text, starts, encoding = lines.text, lines.starts, lines.encoding
    data: list[int] = []
    prev_line = prev_col = 0
    line = 0
    ascii_line = True
    mark_offset = mark_units = 0  # a known (offset, column) on the current line

    def column(offset: int) -> int:
        nonlocal mark_offset, mark_units
        if ascii_line or encoding == UTF32:
            return offset - starts[line]
        if offset < mark_offset:
            mark_offset, mark_units = starts[line], 0
        mark_units += code_units(text[mark_offset:offset], encoding)
        mark_offset = offset
        return mark_units

    def goto(offset: int) -> None:
        nonlocal line, ascii_line, mark_offset, mark_units
        moved = False
        while line + 1 < len(starts) and starts[line + 1] <= offset:
            line += 1
            moved = True
        if moved or not data:
            ascii_line = text[starts[line] : lines.line_end(line)].isascii()
            mark_offset, mark_units = starts[line], 0

    for start, length, kind, modifiers in found:
        end = start + length
        pieces = [(start, end)]
        goto(start)
        if not multiline and end > lines.line_end(line):
            pieces = []
            first = line
            while first < len(starts) and starts[first] < end:
                a = max(start, starts[first])
                b = min(end, lines.line_end(first))
                if b > a:
                    pieces.append((a, b))
                first += 1
        for a, b in pieces:
            goto(a)
            col = column(a)
            width = column(b) - col if b <= lines.line_end(line) else code_units(text[a:b], encoding)
            delta_line = line - prev_line
            data += [delta_line, col - prev_col if delta_line == 0 else col, width, kind, modifiers]
            prev_line, prev_col = line, col
    return data


class _Generation:
    """The per-model token cache of one call: looks entries up in the previous call's and keeps
    only those used now, so a document holds one generation, never every version's tokens."""

    def __init__(self, previous: dict) -> None:
        self.previous: dict = previous
        self.now: dict = {}

    def get(self, key):
        found = self.now.get(key)
        if found is None and (found := self.previous.get(key)) is not None:
            self.now[key] = found
        return found

    def __setitem__(self, key, value) -> None:
        self.now[key] = value

    def __len__(self) -> int:
        return len(self.now)

    def clear(self) -> None:
        self.now.clear()


def tokens_of(
    snapshot: Snapshot, multiline: bool, cancelled=never, start: int = 0, end: int | None = None
) -> list[int]:
    """The encoded tokens of a snapshot (on a worker thread). A full call keeps the models it
    used; a range call adds its models to those, up to about two generations."""
    doc, document = snapshot.doc, snapshot.analysis()
    if cancelled():
        raise Cancelled
    generation = _Generation(doc.token_cache)
    found = semantic_tokens(document, start, end, generation)
    if cancelled():
        raise Cancelled
    if start == 0 and end is None:
        doc.token_cache = generation.now
    else:
        merged = {**generation.previous, **generation.now}
        doc.token_cache = merged if len(merged) <= 2 * len(document.models) + 16 else generation.now
    return encode(snapshot.lines, found, multiline)


def register(server: DcmlServer) -> None:
    def multiline(ls: DcmlServer) -> bool:
        return bool(ls.capability("text_document.semantic_tokens.multiline_token_support", False))

    @server.feature(types.TEXT_DOCUMENT_SEMANTIC_TOKENS_FULL, LEGEND)
    @offloaded(lambda: types.SemanticTokens(data=[]))
    def full(ls: DcmlServer, params: types.SemanticTokensParams):
        doc = ls.document(params.text_document.uri)
        if doc is None:
            return types.SemanticTokens(data=[])
        snapshot, wide = doc.snapshot(), multiline(ls)

        def work(cancelled) -> types.SemanticTokens:
            data = tokens_of(snapshot, wide, cancelled)
            result_id = str(next(_ids))
            doc.remember_tokens(result_id, data)
            return types.SemanticTokens(data=data, result_id=result_id)

        return Background(work)

    @server.feature(types.TEXT_DOCUMENT_SEMANTIC_TOKENS_FULL_DELTA, LEGEND)
    @offloaded(lambda: types.SemanticTokens(data=[]))
    def delta(ls: DcmlServer, params: types.SemanticTokensDeltaParams):
        doc = ls.document(params.text_document.uri)
        if doc is None:
            return types.SemanticTokens(data=[])
        snapshot, wide = doc.snapshot(), multiline(ls)

        def work(cancelled) -> types.SemanticTokens | types.SemanticTokensDelta:
            data = tokens_of(snapshot, wide, cancelled)
            result_id = str(next(_ids))
            previous = doc.tokens_of(params.previous_result_id)
            doc.remember_tokens(result_id, data)
            if previous is None:  # not one we still hold: the whole result
                return types.SemanticTokens(data=data, result_id=result_id)
            return types.SemanticTokensDelta(edits=diff(previous, data), result_id=result_id)

        return Background(work)

    @server.feature(types.TEXT_DOCUMENT_SEMANTIC_TOKENS_RANGE, LEGEND)
    @offloaded(lambda: types.SemanticTokens(data=[]))
    def range_(ls: DcmlServer, params: types.SemanticTokensRangeParams):
        doc = ls.document(params.text_document.uri)
        if doc is None:
            return types.SemanticTokens(data=[])
        snapshot, wide = doc.snapshot(), multiline(ls)
        start, end = snapshot.lines.offsets(params.range)
        return Background(lambda cancelled: types.SemanticTokens(data=tokens_of(snapshot, wide, cancelled, start, end)))


def diff(old: list[int], new: list[int]) -> list[types.SemanticTokensEdit]:
    """One edit replacing what lies between the common prefix and the common suffix."""
    prefix, suffix = common_ends(old, new)
    if prefix == len(old) == len(new):
        return []
    return [
        types.SemanticTokensEdit(
            start=prefix, delete_count=len(old) - prefix - suffix, data=new[prefix : len(new) - suffix]
        )
    ]
