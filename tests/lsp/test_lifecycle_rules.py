"""The session's lifecycle as the LSP specification has it, over raw stdio: requests before
`initialize` and after `shutdown` are answered with errors (never silence), `exit` gives the exit
code, and what is not JSON or not JSON-RPC is answered with id null. (A clean shutdown + exit with
code 0 is covered by test_protocol.)"""

from __future__ import annotations

import pytest

from .raw_server import RawServer

HOVER = {"textDocument": {"uri": "file:///nowhere/x.dcml"}, "position": {"line": 0, "character": 0}}


@pytest.fixture
def server():
    with RawServer() as s:
        yield s


def test_requests_before_initialize_are_server_not_initialized(server):
    reply = server.request(1, "textDocument/hover", HOVER)
    assert reply["error"]["code"] == -32002 and "initialize" in reply["error"]["message"]
    assert server.request(2, "shutdown")["error"]["code"] == -32002
    server.notify("textDocument/didOpen", {"nonsense": True})  # a notification is dropped, not answered
    init = server.initialize(3)
    assert "capabilities" in init["result"]
    assert server.request(4, "textDocument/hover", HOVER)["result"] is None
    assert (
        server.request(5, "initialize", {"processId": None, "rootUri": None, "capabilities": {}})["error"]["code"]
        == -32600
    )  # only once


def test_requests_after_shutdown_are_invalid_request(server):
    server.initialize()
    assert server.request(1, "shutdown")["result"] is None
    reply = server.request(2, "textDocument/hover", HOVER)
    assert reply["error"]["code"] == -32600 and "shut down" in reply["error"]["message"]
    assert server.request(3, "shutdown")["error"]["code"] == -32600
    server.notify("textDocument/didOpen", {"nonsense": True})  # dropped
    server.notify("exit")
    assert server.wait() == 0


def test_exit_without_shutdown_is_exit_code_1(server):
    server.initialize()
    server.notify("exit")
    assert server.wait() == 1


def test_exit_before_initialize_is_exit_code_1(server):
    server.notify("exit")
    assert server.wait() == 1


@pytest.mark.parametrize("body", [b"{this is not json", b'{"jsonrpc": "2.0", "id": 1, "method": ', b""])
def test_parse_errors_are_answered_with_id_null(server, body):
    server.initialize()
    server.send(body)
    reply = server.receive()
    assert "id" in reply and reply["id"] is None and reply["error"]["code"] == -32700, reply
    assert server.request(9, "textDocument/hover", HOVER)["result"] is None


@pytest.mark.parametrize(
    ("body", "msg_id"),
    [(b"42", None), (b"[1, 2]", None), (b'"text"', None), (b"{}", None), (b'{"id": 8, "method": "shutdown"}', 8)],
    ids=["number", "array", "string", "empty-object", "no-jsonrpc"],
)
def test_what_is_not_json_rpc_is_an_invalid_request(server, body, msg_id):
    server.initialize()
    server.send(body)
    reply = server.receive()
    assert reply["id"] == msg_id and reply["error"]["code"] == -32600, reply
    assert server.request(9, "textDocument/hover", HOVER)["result"] is None
