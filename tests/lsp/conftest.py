"""Fixtures for the language server tests: one `dcml-lsp --stdio` per client profile (VS Code,
Neovim, Emacs), shared by the whole session, and helpers that speak in offsets so the tests read
the same under every position encoding."""

from __future__ import annotations

import asyncio
import bisect
import itertools
import re
import sys
from pathlib import Path
from typing import Any

import pytest
import pytest_lsp
from lsprotocol import types
from pygls.protocol import default_converter
from pytest_lsp import ClientServerConfig, LanguageClient, client_capabilities
from pytest_lsp.client import DEFAULT_CLIENT_FEATURES, register_lsp_features

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def seed(name: str) -> str:
    """An example's text (the paper's listings are kept verbatim in `examples/`)."""
    return (EXAMPLES / name).read_text(encoding="utf-8")


BART = seed("listing4-bart.dcml")
PROFILES = ("visual-studio-code", "neovim", "emacs")
SERVER = [sys.executable, "-m", "dcml.lsp", "--stdio"]
TIMEOUT = 20


def _record_diagnostics(client: LanguageClient, params: types.PublishDiagnosticsParams) -> None:
    client.diagnostics[params.uri] = params.diagnostics
    client.published.setdefault(params.uri, []).append(params)  # type: ignore[attr-defined]


def _refresh(client: LanguageClient, params: None) -> None:
    client.refreshes += 1  # type: ignore[attr-defined]


def make_client() -> LanguageClient:
    """pytest-lsp's client, also keeping every publishDiagnostics with its version, and answering
    the refresh requests the profiles' real editors support."""
    client = LanguageClient(converter_factory=default_converter)
    client.published = {}  # type: ignore[attr-defined]
    client.refreshes = 0  # type: ignore[attr-defined]
    features = {
        **DEFAULT_CLIENT_FEATURES,
        types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS: _record_diagnostics,
        types.WORKSPACE_CODE_LENS_REFRESH: _refresh,
        types.WORKSPACE_INLAY_HINT_REFRESH: _refresh,
    }
    register_lsp_features(client, features)
    return client


CONFIG = ClientServerConfig(server_command=SERVER, client_factory=make_client)


HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(config, items) -> None:
    """A reply that the client's capabilities do not allow fails the test, also under plain `pytest`
    (as with `-W error::pytest_lsp.LspSpecificationWarning`)."""
    strict = pytest.mark.filterwarnings("error::pytest_lsp.LspSpecificationWarning")
    for item in items:
        if item.path.is_relative_to(HERE):
            item.add_marker(strict)


@pytest.fixture(scope="session")
def workspace_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("workspace").resolve()
    (root / "models").mkdir()
    (root / "models" / "bart.dcml").write_text(BART, encoding="utf-8")
    (root / "models" / "unicycle.dcml").write_text(seed("unicycle.dcml"), encoding="utf-8")
    return root


async def start(client: LanguageClient, profile: str, root: Path, **options: Any) -> types.InitializeResult:
    params = types.InitializeParams(
        capabilities=client_capabilities(profile),
        root_uri=root.as_uri(),
        workspace_folders=[types.WorkspaceFolder(uri=root.as_uri(), name=root.name)],
        **options,
    )
    result = await client.initialize_session(params)
    client.profile = profile  # type: ignore[attr-defined]
    encoding = result.capabilities.position_encoding or "utf-16"
    client.encoding = str(getattr(encoding, "value", encoding))  # type: ignore[attr-defined]
    client.pull = client.capabilities.text_document.diagnostic is not None  # type: ignore[attr-defined, union-attr]
    client.root = root  # type: ignore[attr-defined]
    client.server_capabilities = result.capabilities  # type: ignore[attr-defined]
    return result


@pytest_lsp.fixture(config=CONFIG, scope="session", params=PROFILES, ids=PROFILES)
async def client(request, lsp_client: LanguageClient, workspace_dir: Path):
    await start(lsp_client, request.param, workspace_dir)
    yield
    await lsp_client.shutdown_session()


# -- positions in the negotiated encoding ----------------------------------------------------------


def units(text: str, encoding: str) -> int:
    if encoding == "utf-16":
        return len(text.encode("utf-16-le")) // 2
    if encoding == "utf-8":
        return len(text.encode("utf-8"))
    return len(text)


_BREAK = re.compile(r"\r\n|\r|\n")


def line_starts(text: str) -> list[int]:
    """Where lines start, with the LSP's line breaks (\n, \r\n, \r)."""
    return [0, *(m.end() for m in _BREAK.finditer(text))]


def position(text: str, offset: int, encoding: str) -> types.Position:
    starts = line_starts(text)
    line = bisect.bisect_right(starts, offset) - 1
    return types.Position(line=line, character=units(text[starts[line] : offset], encoding))


def offset_of(text: str, pos: types.Position, encoding: str) -> int:
    starts = line_starts(text)
    if pos.line >= len(starts):
        return len(text)
    start = starts[pos.line]
    end = starts[pos.line + 1] if pos.line + 1 < len(starts) else len(text)
    end -= len(_BREAK.search(text, start, end).group()) if _BREAK.search(text, start, end) else 0
    count = 0
    for i in range(start, end):
        if count >= pos.character:
            return i
        count += units(text[i], encoding)
    return end


def span_of(text: str, r: types.Range, encoding: str) -> tuple[int, int]:
    return offset_of(text, r.start, encoding), offset_of(text, r.end, encoding)


def apply_edits(text: str, edits, encoding: str) -> str:
    spans = sorted(((span_of(text, e.range, encoding), e.new_text) for e in edits), reverse=True)
    for (a, b), new in spans:
        text = text[:a] + new + text[b:]
    return text


def workspace_edits(edit: types.WorkspaceEdit, uri: str) -> list[types.TextEdit]:
    if edit.document_changes:
        return [e for change in edit.document_changes if change.text_document.uri == uri for e in change.edits]
    return list((edit.changes or {}).get(uri, []))


# -- documents -------------------------------------------------------------------------------------

_names = itertools.count(1)


class Doc:
    """An open document as the client has it."""

    def __init__(self, client: LanguageClient, uri: str, text: str) -> None:
        self.client, self.uri, self.text, self.version = client, uri, text, 1

    @property
    def encoding(self) -> str:
        return self.client.encoding  # type: ignore[attr-defined]

    @property
    def id(self) -> types.TextDocumentIdentifier:
        return types.TextDocumentIdentifier(uri=self.uri)

    def pos(self, needle: str, delta: int = 0, nth: int = 0) -> types.Position:
        """Position of the `nth` occurrence of `needle`, plus `delta` code points."""
        return position(self.text, self.find(needle, nth) + delta, self.encoding)

    def find(self, needle: str, nth: int = 0) -> int:
        at = -1
        for _ in range(nth + 1):
            at = self.text.index(needle, at + 1)
        return at

    def at(self, offset: int) -> types.Position:
        return position(self.text, offset, self.encoding)

    def range(self, start: int, end: int) -> types.Range:
        return types.Range(start=self.at(start), end=self.at(end))

    def text_of(self, r: types.Range) -> str:
        a, b = span_of(self.text, r, self.encoding)
        return self.text[a:b]

    def edit(self, start: int, end: int, new: str) -> None:
        """An incremental change, sent and applied locally."""
        r = self.range(start, end)
        self.text = self.text[:start] + new + self.text[end:]
        self.version += 1
        self.client.text_document_did_change(
            types.DidChangeTextDocumentParams(
                text_document=types.VersionedTextDocumentIdentifier(uri=self.uri, version=self.version),
                content_changes=[types.TextDocumentContentChangePartial(range=r, text=new)],
            )
        )

    def replace_all(self, text: str) -> None:
        self.text = text
        self.version += 1
        self.client.text_document_did_change(
            types.DidChangeTextDocumentParams(
                text_document=types.VersionedTextDocumentIdentifier(uri=self.uri, version=self.version),
                content_changes=[types.TextDocumentContentChangeWholeDocument(text=text)],
            )
        )

    def close(self) -> None:
        self.client.text_document_did_close(types.DidCloseTextDocumentParams(text_document=self.id))

    async def diagnostics(self) -> list[types.Diagnostic]:
        """The diagnostics of the current version: pulled, or waited for as pushed."""
        return await diagnostics(self.client, self.uri, self.version)


def open_doc(client: LanguageClient, text: str, name: str | None = None) -> Doc:
    root: Path = client.root  # type: ignore[attr-defined]
    uri = (root / f"{name or 'doc'}-{next(_names)}.dcml").as_uri()
    client.text_document_did_open(
        types.DidOpenTextDocumentParams(
            text_document=types.TextDocumentItem(uri=uri, language_id="dcml", version=1, text=text)
        )
    )
    return Doc(client, uri, text)


async def diagnostics(client: LanguageClient, uri: str, version: int | None) -> list[types.Diagnostic]:
    if client.pull:  # type: ignore[attr-defined]
        report = await client.text_document_diagnostic_async(
            types.DocumentDiagnosticParams(text_document=types.TextDocumentIdentifier(uri=uri))
        )
        return list(report.items)
    return list((await published(client, uri, version)).diagnostics)


async def published(client: LanguageClient, uri: str, version: int | None) -> types.PublishDiagnosticsParams:
    async def wait() -> types.PublishDiagnosticsParams:
        while True:
            for params in reversed(client.published.get(uri, [])):  # type: ignore[attr-defined]
                if version is None or params.version == version:
                    return params
            await asyncio.sleep(0.002)

    return await asyncio.wait_for(wait(), TIMEOUT)


def codes(items: list[types.Diagnostic]) -> list[str]:
    return sorted(str(d.code) for d in items)
