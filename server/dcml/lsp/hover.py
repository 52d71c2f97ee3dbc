"""Hover: what a name is (kind, doc comment, state index, equation, uses), functions, keywords and
model summaries, with the model's control analysis ("analysing…" while it is computed)."""

from __future__ import annotations

from lsprotocol import types

from ..language.services.hover import hover as hover_at
from .plaintext import markup
from .server import DcmlServer, guarded


def register(server: DcmlServer) -> None:
    @server.feature(types.TEXT_DOCUMENT_HOVER)
    @guarded()
    def hover(ls: DcmlServer, params: types.HoverParams) -> types.Hover | None:
        doc = ls.document(params.text_document.uri)
        if doc is None:
            return None
        lines = doc.lines
        found = hover_at(doc.analysis(), lines.offset(params.position), ls.analyses.of)
        if found is None:
            return None
        formats = ls.capability("text_document.hover.content_format", None)
        return types.Hover(contents=markup(found.markdown, formats), range=lines.range(found.start, found.end))
