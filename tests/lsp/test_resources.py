"""The server's memory stays flat over thousands of edits: no per-edit bookkeeping left behind in
pygls' request table, and semantic-token results kept only as far as delta requests need them.

The server is driven in-process through its real protocol object (every message goes through
`handle_message` exactly as read from the wire), so the tables can be measured directly and the
allocations traced without a second process's noise."""

from __future__ import annotations

import asyncio
import gc
import itertools
import json
import tracemalloc
from typing import Any

import pytest
from dcml.lsp.server import create_server
from lsprotocol import types

from .conftest import BART

EDITS = 3000
TOKENS_EVERY = 10
#: Allowed growth of traced memory from edit 1000 to edit 3000. Before the fix the request table
#: alone grew by ~2 kB an edit (4 MB here) and the token cache by far more.
FLAT = 1_500_000


class Wire:
    """The client's end: answers the server's requests with null, keeps only responses."""

    def __init__(self, server) -> None:
        self.server = server
        self.responses: dict[Any, dict] = {}

    def write(self, data: bytes) -> None:
        message = json.loads(data)
        if "method" in message and "id" in message:  # a request to the client (configuration, …)
            reply = {"jsonrpc": "2.0", "id": message["id"], "result": None}
            asyncio.get_running_loop().call_soon(self.send, reply)
        elif "method" not in message:
            self.responses[message["id"]] = message

    def send(self, message: dict) -> None:
        protocol = self.server.protocol
        protocol.handle_message(protocol.structure_message(message))

    async def request(self, msg_id: Any, method: str, params: Any, timeout: float = 60) -> dict:
        self.send({"jsonrpc": "2.0", "id": msg_id, "method": method, "params": params})
        deadline = asyncio.get_running_loop().time() + timeout
        while msg_id not in self.responses:
            assert asyncio.get_running_loop().time() < deadline, f"no answer to {method}"
            await asyncio.sleep(0.001)
        return self.responses.pop(msg_id)

    def notify(self, method: str, params: Any) -> None:
        self.send({"jsonrpc": "2.0", "method": method, "params": params})


def eleven_kb_document() -> str:
    models = [BART.replace("BEGIN Bart", f"BEGIN Bart{i}") for i in range(10)]
    text = "\n".join(models).replace("k = tt_steer", "k = 0 + tt_steer", 1)
    assert 10_000 < len(text) < 13_000
    return text


def token_results(server) -> int:
    """How many semantic-token results and per-model token lists the server holds, in all."""
    from dcml.language.services import highlight

    held = len(getattr(highlight, "_cache", {}))
    for doc in server.documents:
        held += len(doc.token_results) if hasattr(doc, "token_results") else int(doc.tokens is not None)
        held += len(getattr(doc, "token_cache", ()))
    return held


@pytest.mark.asyncio
async def test_memory_stays_flat_over_thousands_of_edits():
    server = create_server()
    wire = Wire(server)
    server.protocol.set_writer(wire, include_headers=False)
    ids = itertools.count(1)
    client = types.ClientCapabilities()
    init = {"processId": None, "rootUri": None, "capabilities": server.protocol._converter.unstructure(client)}
    # the control analysis off: SymPy's own caches fill as analyses run (bounded, but not flat over
    # this window); that replaced models' analyses are not kept is tested in test_analysis_lsp.py
    init["initializationOptions"] = {"analysis": {"enabled": False}}
    assert "result" in await wire.request(next(ids), "initialize", init)
    wire.notify("initialized", {})
    uri = "file:///memory/model.dcml"
    text = eleven_kb_document()
    item = {"uri": uri, "languageId": "dcml", "version": 1, "text": text}
    wire.notify("textDocument/didOpen", {"textDocument": item})
    at = text.index("k = 0 + ") + 4
    line, column = text.count("\n", 0, at), at - text.rindex("\n", 0, at) - 1
    digits = 1
    table: list[int] = []
    held: list[int] = []
    traced: list[int] = []
    for edit in range(1, EDITS + 1):
        new = str(edit)  # every version's text differs from all the others
        start = {"line": line, "character": column}
        change = {"range": {"start": start, "end": {"line": line, "character": column + digits}}, "text": new}
        digits = len(new)
        wire.notify(
            "textDocument/didChange",
            {"textDocument": {"uri": uri, "version": edit + 1}, "contentChanges": [change]},
        )
        if edit % TOKENS_EVERY == 0:
            answer = await wire.request(next(ids), "textDocument/semanticTokens/full", {"textDocument": {"uri": uri}})
            assert len(answer["result"]["data"]) > 1000
        if edit % 100 == 0:
            await asyncio.sleep(0)  # let timers (debounced diagnostics) run as a live server would
        if edit == 1000:
            gc.collect()
            tracemalloc.start()
        if edit % 1000 == 0:
            gc.collect()
            table.append(len(server.protocol._request_futures))
            held.append(token_results(server))
            traced.append(tracemalloc.get_traced_memory()[0])
    tracemalloc.stop()
    doc = server.document(uri)
    assert doc is not None and doc.version == EDITS + 1 and f"k = {EDITS} + tt_steer" in doc.text
    assert max(table) <= 8, f"pygls' request table grows with the edits: {table}"
    assert held[-1] <= held[0] + 16, f"token results pile up: {held}"
    assert traced[-1] - traced[0] < FLAT, f"memory grows with the edits: {traced}"
