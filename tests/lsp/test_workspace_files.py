"""workspace/symbol over a real workspace folder that holds files no server should read: a FIFO,
links to /dev/zero and /proc/self/fd/0, a link leaving the workspace and an oversized file. The
server answers with the regular files' symbols, in time, and sees a file's later changes."""

from __future__ import annotations

import asyncio
import contextlib
import os
from pathlib import Path

import pytest
import pytest_lsp
from lsprotocol import types
from pytest_lsp import ClientServerConfig, LanguageClient

from .conftest import BART, SERVER, make_client, start

pytestmark = pytest.mark.asyncio(loop_scope="module")

ANSWER_WITHIN = 20  # generous: before the fix the request never came back
MIB = 1024 * 1024


@pytest.fixture(scope="module")
def hostile_workspace(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("hostile").resolve()
    root = base / "ws"
    (root / "models").mkdir(parents=True)
    (root / "models" / "bart.dcml").write_text(BART, encoding="utf-8")
    (root / "alpha.dcml").write_text("BEGIN Alpha\nACTION : v;\nCONFIG : x;\nd(x) = v;\nEND;\n", encoding="utf-8")
    os.mkfifo(root / "fifo.dcml")
    (root / "zero.dcml").symlink_to("/dev/zero")
    (root / "stdin.dcml").symlink_to("/proc/self/fd/0")
    outside = base / "outside.dcml"
    outside.write_text("BEGIN Outside\nACTION : v;\nCONFIG : x;\nd(x) = v;\nEND;\n", encoding="utf-8")
    (root / "outside.dcml").symlink_to(outside)
    (root / "inside-link.dcml").symlink_to(root / "alpha.dcml")  # stays inside: read like the file
    with open(root / "huge.dcml", "w", encoding="utf-8") as f:  # over the size cap: skipped unread
        f.write("BEGIN Huge\nACTION : v;\nCONFIG : x;\nd(x) = v;\nEND;\n")
        f.write(" " * (9 * MIB))
    return root


@pytest_lsp.fixture(config=ClientServerConfig(server_command=SERVER, client_factory=make_client), scope="module")
async def client(lsp_client: LanguageClient, hostile_workspace: Path):
    await start(lsp_client, "neovim", hostile_workspace)
    yield
    with contextlib.suppress(asyncio.TimeoutError):
        await asyncio.wait_for(lsp_client.shutdown_session(), 10)
        return
    if lsp_client._server is not None:  # a server stuck on a read: do not leave it behind
        lsp_client._server.kill()


async def symbols(client, query: str) -> list[types.SymbolInformation]:
    found = await asyncio.wait_for(
        client.workspace_symbol_async(types.WorkspaceSymbolParams(query=query)), ANSWER_WITHIN
    )
    return list(found)


async def test_workspace_symbols_skip_special_files_and_outside_links(client, hostile_workspace: Path):
    found = await symbols(client, "")
    names = {s.name for s in found}
    assert {"Bart", "Alpha", "theta"} <= names
    assert "Outside" not in names  # the link leaves the workspace
    assert "Huge" not in names  # over the size cap
    files = {Path(s.location.uri.removeprefix("file://")).name for s in found}
    assert files == {"bart.dcml", "alpha.dcml", "inside-link.dcml"}


async def test_hover_is_answered_while_the_workspace_is_read(client, hostile_workspace: Path):
    request = asyncio.ensure_future(symbols(client, "Alpha"))
    uri = (hostile_workspace / "alpha.dcml").as_uri()
    text = (hostile_workspace / "alpha.dcml").read_text(encoding="utf-8")
    client.text_document_did_open(
        types.DidOpenTextDocumentParams(
            text_document=types.TextDocumentItem(uri=uri, language_id="dcml", version=1, text=text)
        )
    )
    hover = await asyncio.wait_for(
        client.text_document_hover_async(
            types.HoverParams(text_document=types.TextDocumentIdentifier(uri=uri), position=types.Position(3, 7))
        ),
        ANSWER_WITHIN,
    )
    assert hover is not None and "`v`" in hover.contents.value
    assert any(s.name == "Alpha" for s in await request)
    client.text_document_did_close(
        types.DidCloseTextDocumentParams(text_document=types.TextDocumentIdentifier(uri=uri))
    )


async def test_a_changed_file_is_read_again(client, hostile_workspace: Path):
    path = hostile_workspace / "models" / "later.dcml"
    path.write_text("BEGIN Later\nACTION : v;\nCONFIG : x;\nd(x) = v;\nEND;\n", encoding="utf-8")
    assert any(s.name == "Later" for s in await symbols(client, "Later"))
    path.write_text("BEGIN Renamed\nACTION : v;\nCONFIG : x;\nd(x) = v;\nEND;\n", encoding="utf-8")
    os.utime(path, ns=(1, 1))  # a different mtime even on a coarse clock
    found = {s.name for s in await symbols(client, "")}
    assert "Renamed" in found and "Later" not in found
    path.unlink()
    assert not any(s.name == "Renamed" for s in await symbols(client, "Renamed"))
