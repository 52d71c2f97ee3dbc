"""Code actions (quick fixes from the services' plain edits) and formatting (the core formatter, on
a worker thread: edits for a text that changed meanwhile are refused with ContentModified)."""

from __future__ import annotations

from lsprotocol import types

from ..language.services.fixes import fixes
from ..language.textdiff import common_ends
from . import positions
from .navigation import edit_for
from .server import Background, DcmlServer, guarded, offloaded

_QUICKFIX = types.CodeActionKind.QuickFix


def register(server: DcmlServer) -> None:
    @server.feature(
        types.TEXT_DOCUMENT_CODE_ACTION,
        types.CodeActionOptions(code_action_kinds=[_QUICKFIX], resolve_provider=False),
    )
    @guarded(list)
    def code_actions(ls: DcmlServer, params: types.CodeActionParams) -> list[types.CodeAction]:
        doc = ls.document(params.text_document.uri)
        if doc is None:
            return []
        only = params.context.only if params.context is not None else None
        if only and not any(k == _QUICKFIX or _QUICKFIX.startswith(f"{k}.") for k in only):
            return []
        if not ls.capability("text_document.code_action.code_action_literal_support", None):
            return []  # such clients take only commands; quick fixes need edits
        lines = doc.lines
        start, end = lines.offsets(params.range)
        tags = bool(ls.capability("text_document.publish_diagnostics.tag_support", None))
        actions = []
        for fix in fixes(doc.analysis(), start, end):
            edits = [types.TextEdit(range=lines.range(e.start, e.end), new_text=e.text) for e in fix.edits]
            diagnostics = [positions.diagnostic(lines, fix.diagnostic, tags)] if fix.diagnostic is not None else None
            actions.append(
                types.CodeAction(
                    title=fix.title,
                    kind=_QUICKFIX,
                    diagnostics=diagnostics,
                    edit=edit_for(ls, doc, edits),
                    is_preferred=fix.preferred or None,
                )
            )
        return actions

    @server.feature(types.TEXT_DOCUMENT_FORMATTING)
    @offloaded()
    def formatting(ls: DcmlServer, params: types.DocumentFormattingParams):
        doc = ls.document(params.text_document.uri)
        if doc is None:
            return None
        try:
            from ..language.formatter import FormatError, format_text
        except ImportError:
            ls.log("dcml-lsp: the formatter is not available in this installation", types.MessageType.Warning)
            return None
        snapshot = doc.snapshot()

        def work(cancelled) -> list[types.TextEdit] | FormatError:
            try:
                new = format_text(snapshot.text)
            except FormatError as e:
                return e
            return minimal_edits(snapshot.lines, snapshot.text, new)

        def stale() -> bool:  # the edits are ranges in the snapshot's text
            return not snapshot.current

        def finish(result: list[types.TextEdit] | FormatError) -> list[types.TextEdit] | None:
            if isinstance(result, FormatError):
                ls.log(f"dcml-lsp: not formatted: {result}", types.MessageType.Info)
                return None
            return result

        return Background(work, stale, finish)


def minimal_edits(lines: positions.LineMap, old: str, new: str) -> list[types.TextEdit]:
    """One edit covering what differs between `old` and `new` (cursor and folds elsewhere stay put)."""
    if old == new:
        return []
    prefix, suffix = common_ends(old, new)
    if prefix and old[prefix - 1] == "\r":  # never split a \r\n line break
        prefix -= 1
    if suffix and old[len(old) - suffix] == "\n" and old[len(old) - suffix - 1 : len(old) - suffix] == "\r":
        suffix -= 1
    return [types.TextEdit(range=lines.range(prefix, len(old) - suffix), new_text=new[prefix : len(new) - suffix])]
