"""Open documents: their text (kept in sync incrementally), version, and analysis.

pygls' own document store splits lines on every Unicode line break (so U+2028 or a form feed in a
comment would shift its idea of the lines from the client's) and raises on edits to documents it
does not know; this store follows the LSP's line breaks and ignores edits to closed documents.
Each document keeps its own `Analyzer`, so re-analysis after an edit only redoes the changed models.

Edits are applied on the event loop; long work runs on worker threads from a `Snapshot` (the text
and version at one revision), and the analyzer is used under the document's lock, one call at a time.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, field

from lsprotocol import types

from ..language import Analyzer, Document
from .positions import UTF16, LineMap

#: Semantic-token results kept per document for delta requests: the client asks for a delta
#: against its last result, so a handful covers answers that crossed in flight.
TOKEN_RESULTS = 4


@dataclass(frozen=True, eq=False)
class Snapshot:
    """A document at one revision, for work off the event loop."""

    doc: OpenDocument
    text: str
    version: int | None
    revision: int
    lines: LineMap

    @property
    def uri(self) -> str:
        return self.doc.uri

    @property
    def current(self) -> bool:
        """Still the document's latest revision (no edit since)."""
        return self.doc.revision == self.revision and not self.doc.closed

    def analysis(self) -> Document:
        return self.doc.analysis_at(self.revision, self.text)


@dataclass(eq=False)
class OpenDocument:
    uri: str
    text: str
    version: int | None
    encoding: str = UTF16
    analyzer: Analyzer = field(default_factory=Analyzer)
    #: Bumped on every change; analysis and line maps are cached per revision.
    revision: int = 0
    #: The last few semantic tokens answers (result id → data), for delta requests.
    token_results: OrderedDict[str, list[int]] = field(default_factory=OrderedDict, repr=False)
    #: Each model's tokens by its text (see `highlight.semantic_tokens`), for the last call only.
    token_cache: dict = field(default_factory=dict, repr=False)
    closed: bool = False
    #: Held while the analyzer runs (it keeps state between calls); shared with a re-opened copy.
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    _tokens_lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    _lines: LineMap | None = None
    _document: Document | None = None
    _analysed: int = -1

    @property
    def lines(self) -> LineMap:
        if self._lines is None or self._lines.text is not self.text:
            self._lines = LineMap(self.text, self.encoding)
        return self._lines

    @property
    def analysed(self) -> bool:
        return self._analysed == self.revision

    def analysis(self) -> Document:
        """The checked document for the current text (analysed now if the text changed; if a
        worker is analysing it already, this waits for that result rather than redoing it)."""
        return self.analysis_at(self.revision, self.text)

    def analysis_at(self, revision: int, text: str) -> Document:
        """The checked document of `text`, the text at `revision`; safe from any thread."""
        with self.lock:
            if self._document is not None and self._analysed == revision:
                return self._document
            document = self.analyzer.analyze(text)
            if revision >= self._analysed:  # never replace a newer revision's analysis
                self._document, self._analysed = document, revision
            return document

    def snapshot(self) -> Snapshot:
        """The current text, version and line map; take on the event loop."""
        return Snapshot(self, self.text, self.version, self.revision, self.lines)

    def remember_tokens(self, result_id: str, data: list[int]) -> None:
        with self._tokens_lock:
            self.token_results[result_id] = data
            while len(self.token_results) > TOKEN_RESULTS:
                self.token_results.popitem(last=False)

    def tokens_of(self, result_id: str | None) -> list[int] | None:
        with self._tokens_lock:
            return self.token_results.get(result_id) if result_id is not None else None

    def apply(self, changes, version: int | None) -> None:
        for change in changes:
            if isinstance(change, types.TextDocumentContentChangePartial) and change.range is not None:
                lines = self.lines
                start, end = lines.offsets(change.range)
                text = self.text[:start] + change.text + self.text[end:]
                self._lines = lines.edited(start, end, change.text, text)  # (not a scan of the whole text)
                self.text = text
            else:
                self.text = change.text
            self.revision += 1
        self.version = version


class DocumentStore:
    def __init__(self) -> None:
        self._open: dict[str, OpenDocument] = {}
        self.encoding = UTF16

    def open(self, item: types.TextDocumentItem) -> OpenDocument:
        doc = OpenDocument(item.uri, item.text, item.version, self.encoding)
        old = self._open.get(item.uri)
        if old is not None:  # re-opened: keep the analyzer's cache (and the lock that guards it)
            doc.analyzer, doc.lock = old.analyzer, old.lock
            old.closed = True
        self._open[item.uri] = doc
        return doc

    def close(self, uri: str) -> OpenDocument | None:
        doc = self._open.pop(uri, None)
        if doc is not None:
            doc.closed = True
        return doc

    def get(self, uri: str) -> OpenDocument | None:
        return self._open.get(uri)

    def __iter__(self):
        return iter(list(self._open.values()))

    def __contains__(self, uri: str) -> bool:
        return uri in self._open
