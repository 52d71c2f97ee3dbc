"""Long requests on a big document do not hold up the others: a hover or a completion sent after a
semantic-tokens, document-symbol or formatting request on a ~5 MB document is answered first
(order of arrival, never wall time). Cancellation still answers, a formatting computed for a text
that changed meanwhile is refused, and a request still sees every edit sent before it."""

from __future__ import annotations

import asyncio
import contextlib
from concurrent.futures import Future

import pytest
import pytest_lsp
from lsprotocol import types
from pygls.exceptions import JsonRpcException
from pytest_lsp import ClientServerConfig, LanguageClient

from .conftest import BART, SERVER, Doc, make_client, open_doc, start

pytestmark = pytest.mark.asyncio(loop_scope="module")

WAIT = 600  # seconds: generous, a loaded machine analyses 5 MB slowly; the tests assert order only
REQUEST_CANCELLED, CONTENT_MODIFIED = -32800, -32801


def big_text(size: int = 5_000_000) -> str:
    count = size // len(BART) + 1
    return "\n".join(BART.replace("BEGIN Bart", f"BEGIN Bart{i}") for i in range(count))


@pytest_lsp.fixture(config=ClientServerConfig(server_command=SERVER, client_factory=make_client), scope="module")
async def client(lsp_client: LanguageClient, tmp_path_factory):
    await start(lsp_client, "visual-studio-code", tmp_path_factory.mktemp("big").resolve())
    yield
    with contextlib.suppress(asyncio.TimeoutError):
        await asyncio.wait_for(lsp_client.shutdown_session(), 60)
        return
    if lsp_client._server is not None:
        lsp_client._server.kill()


@pytest.fixture(scope="module")
def big(client) -> Doc:
    return open_doc(client, big_text(), "big")


class Arrivals:
    """Sends requests with known ids and records the order their answers arrive in."""

    def __init__(self, client: LanguageClient, tag: str) -> None:
        self.client, self.tag, self.order = client, tag, []
        self.futures: dict[str, Future] = {}

    def send(self, name: str, method: str, params) -> str:
        msg_id = f"{self.tag}-{name}"
        future = self.client.protocol.send_request(method, params, msg_id=msg_id)
        future.add_done_callback(lambda _: self.order.append(name))
        self.futures[name] = future
        return msg_id

    async def result(self, name: str):
        return await asyncio.wait_for(asyncio.wrap_future(self.futures[name]), WAIT)


def hover_params(doc: Doc) -> types.HoverParams:
    return types.HoverParams(text_document=doc.id, position=doc.pos("k * sin"))


async def test_hover_is_answered_before_the_tokens_of_a_big_document(client, big):
    arrivals = Arrivals(client, "tokens")
    arrivals.send("tokens", types.TEXT_DOCUMENT_SEMANTIC_TOKENS_FULL, types.SemanticTokensParams(text_document=big.id))
    arrivals.send("hover", types.TEXT_DOCUMENT_HOVER, hover_params(big))
    hover = await arrivals.result("hover")
    assert "**variable** `k`" in hover.contents.value
    tokens = await arrivals.result("tokens")
    assert len(tokens.data) > 5 * 100_000
    assert arrivals.order == ["hover", "tokens"]


async def test_completion_is_answered_before_the_symbols_of_a_big_document(client, big):
    arrivals = Arrivals(client, "symbols")
    at = big.pos("k * sin")
    arrivals.send("symbols", types.TEXT_DOCUMENT_DOCUMENT_SYMBOL, types.DocumentSymbolParams(text_document=big.id))
    arrivals.send(
        "completion", types.TEXT_DOCUMENT_COMPLETION, types.CompletionParams(text_document=big.id, position=at)
    )
    completion = await arrivals.result("completion")
    assert any(item.label == "tt_wheel_radius" for item in completion.items)
    symbols = await arrivals.result("symbols")
    assert len(symbols) == big.text.count("BEGIN Bart")
    assert arrivals.order == ["completion", "symbols"]


async def test_a_long_request_can_be_cancelled(client, big):
    arrivals = Arrivals(client, "cancel")
    params = types.SemanticTokensDeltaParams(text_document=big.id, previous_result_id="none")
    msg_id = arrivals.send("tokens", types.TEXT_DOCUMENT_SEMANTIC_TOKENS_FULL_DELTA, params)
    arrivals.send("hover", types.TEXT_DOCUMENT_HOVER, hover_params(big))
    await arrivals.result("hover")  # the tokens are still being computed: cancel them
    client.protocol.notify(types.CANCEL_REQUEST, types.CancelParams(id=msg_id))
    with pytest.raises(JsonRpcException) as raised:
        await arrivals.result("tokens")
    assert raised.value.code == REQUEST_CANCELLED


async def test_formatting_for_a_changed_text_is_refused(client):
    doc = open_doc(client, "\n".join(BART.replace("BEGIN Bart", f"BEGIN B{i}") for i in range(300)), "stale")
    options = types.FormattingOptions(tab_size=4, insert_spaces=True)
    messy = doc.find("k = ") + 3
    doc.edit(messy, messy, "   ")  # something to format
    arrivals = Arrivals(client, "stale")
    params = types.DocumentFormattingParams(text_document=doc.id, options=options)
    arrivals.send("format", types.TEXT_DOCUMENT_FORMATTING, params)
    doc.edit(0, 0, "/* edited while formatting */\n")  # the edits computed for the old text would land wrong
    with pytest.raises(JsonRpcException) as raised:
        await arrivals.result("format")
    assert raised.value.code == CONTENT_MODIFIED
    edits = await asyncio.wait_for(client.text_document_formatting_async(params), WAIT)
    assert edits  # asked again, for the current text: answered
    doc.close()


async def test_a_long_request_sees_the_edits_before_it(client):
    doc = open_doc(client, BART, "ordered")
    at = doc.find("BEGIN Bart") + len("BEGIN ")
    doc.edit(at, at + len("Bart"), "Renamed")
    (model,) = await asyncio.wait_for(
        client.text_document_document_symbol_async(types.DocumentSymbolParams(text_document=doc.id)), WAIT
    )
    assert model.name == "Renamed"
    doc.edit(at, at + len("Renamed"), "Again")
    tokens = client.text_document_semantic_tokens_full_async(types.SemanticTokensParams(text_document=doc.id))
    doc.edit(at, at + len("Again"), "Third")  # after the request: not seen by it, nor mixed into it
    symbols = await asyncio.wait_for(
        client.text_document_document_symbol_async(types.DocumentSymbolParams(text_document=doc.id)), WAIT
    )
    assert [s.name for s in symbols] == ["Third"]
    assert (await asyncio.wait_for(tokens, WAIT)).data
    doc.close()


async def test_hover_is_answered_before_formatting(client, big):
    arrivals = Arrivals(client, "format")
    options = types.FormattingOptions(tab_size=4, insert_spaces=True)
    msg_id = arrivals.send(
        "format", types.TEXT_DOCUMENT_FORMATTING, types.DocumentFormattingParams(text_document=big.id, options=options)
    )
    arrivals.send("hover", types.TEXT_DOCUMENT_HOVER, hover_params(big))
    await arrivals.result("hover")
    assert arrivals.order == ["hover"]
    client.protocol.notify(types.CANCEL_REQUEST, types.CancelParams(id=msg_id))  # no need to wait for it
    with contextlib.suppress(JsonRpcException):
        await arrivals.result("format")
