"""The server as a process: command line, raw JSON-RPC over stdio and TCP, malformed messages."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time

import pytest
from dcml import __version__
from dcml.motion_contract import COMMANDS as MOTION_COMMANDS

from .conftest import BART

LSP = [sys.executable, "-m", "dcml.lsp"]


def test_help_and_version():
    out = subprocess.run([*LSP, "--help"], capture_output=True, text=True, check=True).stdout
    assert "--stdio" in out and "--tcp HOST:PORT" in out
    out = subprocess.run([*LSP, "--version"], capture_output=True, text=True, check=True).stdout
    assert out.strip() == f"dcml-lsp {__version__}"
    bad = subprocess.run([*LSP, "--tcp", "nonsense"], capture_output=True, text=True)
    assert bad.returncode == 2 and "HOST:PORT" in bad.stderr


class Raw:
    """A minimal JSON-RPC peer over byte streams, for messages no well-behaved client sends."""

    def __init__(self, read, write) -> None:
        self.read, self.write = read, write
        self.notifications: list[dict] = []

    def send(self, message: dict | bytes) -> None:
        body = message if isinstance(message, bytes) else json.dumps(message).encode()
        self.write(b"Content-Length: %d\r\n\r\n" % len(body) + body)

    def receive(self) -> dict:
        length = 0
        while True:
            line = self.readline()
            if line in (b"\r\n", b""):
                break
            if line.lower().startswith(b"content-length:"):
                length = int(line.split(b":")[1])
        return json.loads(self.read(length))

    def readline(self) -> bytes:
        out = b""
        while not out.endswith(b"\n"):
            ch = self.read(1)
            if not ch:
                return out
            out += ch
        return out

    def request(self, msg_id, method: str, params) -> dict:
        self.send({"jsonrpc": "2.0", "id": msg_id, "method": method, "params": params})
        while True:
            message = self.receive()
            if message.get("id") == msg_id and "method" not in message:
                return message
            if "method" in message and "id" in message:  # a request from the server: refuse politely
                self.send({"jsonrpc": "2.0", "id": message["id"], "result": None})
            else:
                self.notifications.append(message)

    def notify(self, method: str, params) -> None:
        self.send({"jsonrpc": "2.0", "method": method, "params": params})


def session(raw: Raw, tmp_path) -> None:
    init = raw.request(1, "initialize", {"processId": None, "rootUri": tmp_path.as_uri(), "capabilities": {}})
    capabilities = init["result"]["capabilities"]
    assert init["result"]["serverInfo"] == {"name": "dcml-lsp", "version": __version__}
    assert capabilities["positionEncoding"] == "utf-16"
    assert capabilities["textDocumentSync"]["change"] == 2  # incremental
    assert set(capabilities["executeCommandProvider"]["commands"]) == {
        "dcml.generate",
        "dcml.preview",
        *MOTION_COMMANDS,
    }
    raw.notify("initialized", {})
    uri = (tmp_path / "bart.dcml").as_uri()
    raw.notify("textDocument/didOpen", {"textDocument": {"uri": uri, "languageId": "dcml", "version": 1, "text": BART}})
    # malformed: not JSON, a wrong params type, a missing field, an unknown method, garbage notifications
    raw.send(b"{this is not json")
    bad = raw.request(2, "textDocument/hover", {"textDocument": 42, "position": "here"})
    assert bad["error"]["code"] == -32602 and "textDocument/hover" in bad["error"]["message"]
    bad = raw.request(3, "textDocument/completion", {"position": {"line": 0, "character": 0}})
    assert bad["error"]["code"] == -32602
    bad = raw.request(
        4, "textDocument/definition", {"textDocument": {"uri": uri}, "position": {"line": -1, "character": 0}}
    )
    assert bad["error"]["code"] == -32602
    assert raw.request(5, "dcml/unknown", {})["error"]["code"] == -32601
    raw.notify("textDocument/didChange", {"textDocument": {"uri": uri}, "contentChanges": "garbage"})
    raw.notify("textDocument/didChange", {"nonsense": True})
    raw.send({"jsonrpc": "2.0", "id": 99, "result": "a response nobody asked for"})
    # still serving, with the document intact
    hover = raw.request(
        6, "textDocument/hover", {"textDocument": {"uri": uri}, "position": {"line": 6, "character": 1}}
    )
    assert "**variable** `k`" in hover["result"]["contents"]["value"]
    assert raw.request(7, "shutdown", None)["result"] is None
    raw.notify("exit", None)


def test_stdio_survives_malformed_messages(tmp_path):
    proc = subprocess.Popen([*LSP, "--stdio"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:

        def write(data: bytes) -> None:
            proc.stdin.write(data)
            proc.stdin.flush()

        session(Raw(proc.stdout.read, write), tmp_path)
        assert proc.wait(timeout=20) == 0
    finally:
        proc.kill()
        proc.wait()
    assert "please report this" not in proc.stderr.read().decode()  # no handler failed


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_tcp(tmp_path):
    port = _free_port()
    proc = subprocess.Popen([*LSP, "--tcp", f"127.0.0.1:{port}"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 20
        while True:
            try:
                sock = socket.create_connection(("127.0.0.1", port), timeout=20)
                break
            except OSError:
                if time.monotonic() > deadline or proc.poll() is not None:
                    pytest.fail(f"dcml-lsp --tcp did not listen: {proc.stderr.read().decode()}")
                time.sleep(0.05)
        with sock:
            reader = sock.makefile("rb")
            session(Raw(reader.read, sock.sendall), tmp_path)
        proc.wait(timeout=20)
    finally:
        proc.kill()
        proc.wait()
