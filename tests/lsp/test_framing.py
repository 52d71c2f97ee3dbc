"""Message framing: a lying or absurd `Content-Length`, a bad header or an unparsable body costs at
most that one message; the server stays up and answers the next valid request."""

from __future__ import annotations

import json

import pytest

from .raw_server import RawServer

HOVER = {"textDocument": {"uri": "file:///nowhere/x.dcml"}, "position": {"line": 0, "character": 0}}


def still_serving(server: RawServer, msg_id: int = 100) -> None:
    """A valid request after the bad bytes is answered, and the process is alive."""
    reply = server.request(msg_id, "textDocument/hover", HOVER)
    assert reply.get("result", "missing") is None and "error" not in reply, reply
    assert server.proc.poll() is None


@pytest.fixture
def server():
    with RawServer() as s:
        s.initialize()
        yield s


@pytest.mark.parametrize("length", [10**12, 2**63, 10**40], ids=["terabyte", "2**63", "overflow"])
def test_a_huge_content_length_is_refused_and_survived(server, length):
    server.send(b"{}", length=length)
    still_serving(server)
    server.request(101, "shutdown")
    server.notify("exit")
    assert server.wait() == 0
    log = server.stderr()
    assert "MemoryError" not in log and "OverflowError" not in log and "Traceback" not in log, log
    assert "64 MiB" in log and str(length) in log, log  # says what was refused and why


def test_a_content_length_a_few_bytes_short(server):
    body = json.dumps({"jsonrpc": "2.0", "id": 1, "method": "textDocument/hover", "params": HOVER}).encode()
    server.send(body, length=len(body) - 3)
    error = server.receive()
    assert error["id"] is None and error["error"]["code"] == -32700  # the truncated body is a parse error
    still_serving(server)


def test_a_content_length_a_few_bytes_long(server):
    body = json.dumps({"jsonrpc": "2.0", "id": 1, "method": "textDocument/hover", "params": HOVER}).encode()
    server.send(body, length=len(body) + 5)  # takes the first bytes of the next message's header
    server.send({"jsonrpc": "2.0", "id": 2, "method": "textDocument/hover", "params": HOVER})
    assert server.response(1)["result"] is None  # both messages are recovered
    assert server.response(2)["result"] is None
    still_serving(server)


@pytest.mark.parametrize(
    "garbage",
    [
        b"Content-Length: many\r\n\r\n{}",
        b"Content-Length: -5\r\n\r\n",
        b"no header at all\r\n\r\n",
        b"\r\n\r\n\r\n",
        b"Content-Type: application/vscode-jsonrpc\r\n\r\n{}",
        b"x" * 100_000,  # a long line without a break
        b"\xff\xfe\x00garbage",
    ],
    ids=["not-a-number", "negative", "no-header", "blank-lines", "no-length", "long-line", "binary"],
)
def test_bad_headers_are_skipped(server, garbage):
    server.write(garbage)
    still_serving(server)


def test_a_body_that_is_not_utf8(server):
    server.send(b'{"jsonrpc": "2.0", "id": 1, "method": "\xff\xfe"}')
    error = server.receive()
    assert error["id"] is None and error["error"]["code"] == -32700
    still_serving(server)


def test_headers_in_any_case_and_with_content_type(server):
    body = json.dumps({"jsonrpc": "2.0", "id": 7, "method": "textDocument/hover", "params": HOVER}).encode()
    server.write(
        b"content-length: %d\r\nContent-Type: application/vscode-jsonrpc; charset=utf-8\r\n\r\n" % len(body) + body
    )
    assert server.response(7)["result"] is None


def test_the_stdin_reader_serves_what_arrived_together_without_going_back_to_its_thread():
    """Three messages in one chunk: one read on the thread, then each line and body from the buffer
    (a long line comes in pieces of MAX_LINE; a large body is read at once; the end gives the rest)."""
    import asyncio
    import io

    from dcml.lsp import framing

    messages = b"".join(b"Content-Length: 2\r\n\r\n{}" for _ in range(3))
    long_line = b"x" * (framing.MAX_LINE + 5) + b"\n"
    body = b"y" * (framing.CHUNK * 3)
    stream = io.BufferedReader(io.BytesIO(messages + long_line + body + b"tail"), buffer_size=framing.CHUNK)
    reader = framing.StdinReader(stream)
    trips = []
    some = reader._some
    reader._some = lambda: trips.append(1) or some()

    async def main() -> list[bytes]:
        parts = []
        for _ in range(3):
            parts += [await reader.readline(), await reader.readline(), await reader.read(2)]
        assert len(trips) == 1, "the three messages came in one read"
        parts += [await reader.readline(), await reader.readline()]
        reader.buffer.clear()  # (the rest of the chunk: the body's start)
        stream.seek(len(messages) + len(long_line))
        parts += [await reader.read(len(body)), await reader.readline(), await reader.readline()]
        return parts

    try:
        parts = asyncio.run(main())
    finally:
        reader.close()
    assert parts[:9] == [b"Content-Length: 2\r\n", b"\r\n", b"{}"] * 3
    assert parts[9] == b"x" * framing.MAX_LINE and parts[10] == b"xxxxx\n"
    assert parts[11] == body and parts[12:] == [b"tail", b""]


def test_a_pipe_is_read_on_the_event_loop_without_a_thread():
    """Stdin as a pipe (as editors start the server) is read on the loop: messages that came
    together are served from one read, a body larger than a read comes in chunks, the end of the
    input ends it; and no reader thread is started (a message wakes the loop only)."""
    import asyncio
    import io
    import os
    import threading

    from dcml.lsp import framing

    messages = b"".join(b"Content-Length: 2\r\n\r\n{}" for _ in range(3))
    body = b"y" * (framing.CHUNK * 3)
    read_end, write_end = os.pipe()
    stream = os.fdopen(read_end, "rb", buffering=framing.CHUNK)
    reader = framing.stdin_reader(stream)
    assert isinstance(reader, framing.PipeReader)
    os.write(write_end, messages)

    def rest() -> None:  # (more than a pipe holds: written while the loop reads)
        with os.fdopen(write_end, "wb") as out:
            out.write(body + b"tail")

    async def main() -> list[bytes]:
        parts = []
        for _ in range(3):
            parts += [await reader.readline(), await reader.readline(), await reader.read(2)]
        writer = threading.Thread(target=rest)
        writer.start()
        framer = framing.Framer(reader)
        parts += [await framer.read(len(body)), await reader.readline(), await reader.readline()]
        writer.join()
        return parts

    try:
        parts = asyncio.run(main())
        assert not reader.executor._threads, "a thread was started to read the pipe"
    finally:
        reader.close()
        stream.close()
    assert parts[:9] == [b"Content-Length: 2\r\n", b"\r\n", b"{}"] * 3
    assert parts[9] == body and parts[10:] == [b"tail", b""]
    assert isinstance(framing.stdin_reader(io.BufferedReader(io.BytesIO(b""))), framing.StdinReader)
