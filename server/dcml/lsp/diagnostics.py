"""Diagnostics: pushed after a quiet time following each edit (latest version wins), on open and on
save; or pulled (textDocument/diagnostic) by clients that support it, which then get no pushes.
Both are computed on a worker thread from a snapshot; a pushed result for a revision that an edit
has since replaced is dropped (that edit's own publication follows). Once a document's diagnostics
are out, its models' control analyses are asked for (see `analyses`)."""

from __future__ import annotations

import asyncio
import functools

from lsprotocol import types

from ..language.document import Document
from . import positions
from .documents import Snapshot
from .server import Background, DcmlServer, offloaded


class Publisher:
    def __init__(self, server: DcmlServer) -> None:
        self.server = server
        self._timers: dict[str, asyncio.TimerHandle] = {}
        self._published: dict[str, int] = {}  # uri → revision last published

    def schedule(self, uri: str, immediately: bool = False, force: bool = False) -> None:
        if self.server.diagnostic_mode != "push":
            return
        timer = self._timers.pop(uri, None)
        if timer is not None:
            timer.cancel()  # a newer edit supersedes the pending publication
        if force:
            self._published.pop(uri, None)
        delay = 0 if immediately else self.server.settings.debounce_ms / 1000
        self._timers[uri] = asyncio.get_running_loop().call_later(delay, self.publish, uri)

    def publish(self, uri: str) -> None:
        self._timers.pop(uri, None)
        doc = self.server.document(uri)
        if doc is None or self._published.get(uri) == doc.revision:
            return
        snapshot = doc.snapshot()
        future = self.server.worker.submit(_pushed, snapshot, tag_support(self.server))
        future.add_done_callback(functools.partial(self._send, snapshot))

    def _send(self, snapshot: Snapshot, future: asyncio.Future) -> None:
        try:
            pushed = future.result()
        except Exception:
            self.server.log_exception("diagnostics")
            return
        if pushed is None or not snapshot.current or self.server.document(snapshot.uri) is not snapshot.doc:
            return  # edited (or closed) meanwhile
        items, document = pushed
        self.server.text_document_publish_diagnostics(
            types.PublishDiagnosticsParams(uri=snapshot.uri, diagnostics=items, version=snapshot.version)
        )
        self._published[snapshot.uri] = snapshot.revision
        self.server.analyses.published(snapshot.uri, document)  # then the slow analyses, off the loop

    def clear(self, uri: str) -> None:
        timer = self._timers.pop(uri, None)
        if timer is not None:
            timer.cancel()
        self._published.pop(uri, None)
        self.server.analyses.closed(uri)
        if self.server.diagnostic_mode == "push":
            self.server.text_document_publish_diagnostics(types.PublishDiagnosticsParams(uri=uri, diagnostics=[]))


def tag_support(server: DcmlServer) -> bool:
    return bool(server.capability("text_document.publish_diagnostics.tag_support", None))


def _pushed(snapshot: Snapshot, tags: bool) -> tuple[list[types.Diagnostic], Document] | None:
    """The diagnostics to push and the checked document, or None if an edit came while the job
    waited (its own follows)."""
    return (diagnostics_of(snapshot, tags), snapshot.analysis()) if snapshot.current else None


def diagnostics_of(snapshot: Snapshot, tags: bool) -> list[types.Diagnostic]:
    """The snapshot's diagnostics in LSP terms (on a worker thread)."""
    document = snapshot.analysis()
    return [positions.diagnostic(snapshot.lines, d, tags) for d in document.diagnostics]


def register(server: DcmlServer) -> None:
    @server.feature(
        types.TEXT_DOCUMENT_DIAGNOSTIC,
        types.DiagnosticOptions(identifier="dcml", inter_file_dependencies=False, workspace_diagnostics=False),
    )
    @offloaded(lambda: types.RelatedFullDocumentDiagnosticReport(items=[]))
    def pull(ls: DcmlServer, params: types.DocumentDiagnosticParams):
        doc = ls.document(params.text_document.uri)
        if doc is None:
            return types.RelatedFullDocumentDiagnosticReport(items=[])
        result_id = f"{id(doc)}:{doc.revision}"
        if params.previous_result_id == result_id:
            return types.RelatedUnchangedDocumentDiagnosticReport(result_id=result_id)
        snapshot, tags = doc.snapshot(), tag_support(ls)

        def work(cancelled) -> types.RelatedFullDocumentDiagnosticReport:
            return types.RelatedFullDocumentDiagnosticReport(items=diagnostics_of(snapshot, tags), result_id=result_id)

        def finish(report: types.RelatedFullDocumentDiagnosticReport) -> types.RelatedFullDocumentDiagnosticReport:
            if snapshot.current:  # then the slow analyses, off the loop (the document is analysed)
                ls.analyses.published(snapshot.uri, snapshot.analysis())
            return report

        return Background(work, finish=finish)
