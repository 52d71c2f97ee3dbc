"""`workspace/didChangeWatchedFiles`: files changed on disk by someone other than the editor.

A `.dcml` file that is not open is analysed again from disk (on a worker thread) and its
diagnostics pushed (none once it is deleted), or, for a client that pulls diagnostics, the client is
asked to pull again; an open one is the editor's, and its buffer wins.
A changed `.toml` may be a model's scenario: the client is asked to refresh its code lenses
(Simulate and Plan appear or go)."""

from __future__ import annotations

import functools
from pathlib import Path

from lsprotocol import types
from pygls.uris import to_fs_path

from ..language import Analyzer, decode
from . import positions, workspace
from .diagnostics import tag_support
from .server import DcmlServer, guarded


def _diagnostics(path: Path, roots: list[Path], encoding: str, tags: bool) -> list[types.Diagnostic] | None:
    """The file's diagnostics, or None when it is not a readable regular file inside the workspace."""
    real = workspace.inside(path, roots)
    got = workspace.read_regular(real) if real is not None else None
    if got is None:
        return None
    text, _ = decode(got[1])
    lines = positions.LineMap(text, encoding)
    return [positions.diagnostic(lines, d, tags) for d in Analyzer().analyze(text).diagnostics]


def _publish(ls: DcmlServer, uri: str, future) -> None:
    try:
        items = future.result()
    except Exception:
        ls.log_exception("didChangeWatchedFiles")
        return
    if items is not None and ls.document(uri) is None:  # opened meanwhile: the buffer's own follow
        ls.text_document_publish_diagnostics(types.PublishDiagnosticsParams(uri=uri, diagnostics=items))


def register(server: DcmlServer) -> None:
    @server.feature(types.WORKSPACE_DID_CHANGE_WATCHED_FILES)
    @guarded()
    def changed(ls: DcmlServer, params: types.DidChangeWatchedFilesParams) -> None:
        scenarios = refresh = False
        for event in params.changes:
            scenarios |= event.uri.endswith(".toml")
            path = to_fs_path(event.uri)
            if not event.uri.endswith(".dcml") or not path or ls.document(event.uri) is not None:
                continue
            if ls.diagnostic_mode != "push":
                refresh = True  # a pulling client asks again for what it shows
                continue
            if event.type == types.FileChangeType.Deleted:
                ls.text_document_publish_diagnostics(types.PublishDiagnosticsParams(uri=event.uri, diagnostics=[]))
                continue
            future = ls.worker.submit(
                _diagnostics, Path(path), workspace.folders(ls), ls.documents.encoding, tag_support(ls)
            )
            future.add_done_callback(functools.partial(_publish, ls, event.uri))
        if refresh and ls.capability("workspace.diagnostics.refresh_support", False):
            ls.workspace_diagnostic_refresh(None)
        if scenarios and ls.settings.code_lens and ls.capability("workspace.code_lens.refresh_support", False):
            ls.workspace_code_lens_refresh(None)
