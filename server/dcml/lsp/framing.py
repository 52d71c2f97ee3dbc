"""Reading `Content-Length` framed JSON-RPC messages, robustly.

pygls' reader trusts the header: a huge length makes it allocate the whole body (MemoryError or
OverflowError, and the server dies), and a length a few bytes off leaves every later message out of
step, so the server runs on but answers nothing. This reader replaces pygls' `run_async` loop:

- a body over `MAX_BODY` is refused with a log line (and a message to the user) and not read;
- a header line that is not understood is skipped, and a `Content-Length:` is found even after
  stray bytes on its line, so the stream resynchronises on the next message;
- a body that is not JSON is answered with ParseError (id null) and searched for the next header;
  a body with bytes after its JSON value (a length that was too long) gives those bytes back.

The messages themselves are handled by the protocol, as pygls does.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import os
import re
import stat
import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from typing import Any, BinaryIO, Protocol

from lsprotocol import types
from pygls.exceptions import JsonRpcException
from pygls.io_ import StdoutWriter

log = logging.getLogger("dcml.lsp.framing")

#: The largest message body read (a document of this size is far beyond anything edited as DCML).
MAX_BODY = 64 * 1024 * 1024
MAX_BODY_TEXT = "64 MiB"
#: Header lines are read in pieces of at most this size, so a stream without line breaks costs no memory.
MAX_LINE = 64 * 1024
#: The most bytes read from stdin at once (what has arrived, up to this).
CHUNK = 64 * 1024
PARSE_ERROR = -32700

_LENGTH = re.compile(rb"content-length[ \t]*:[ \t]*([^\r\n]*)", re.IGNORECASE)
_OTHER_HEADER = re.compile(rb"^[A-Za-z][A-Za-z0-9-]*[ \t]*:")
_decoder = json.JSONDecoder()
_SPACE = re.compile(r"[ \t\r\n]*")


class Reader(Protocol):
    async def readline(self) -> bytes: ...

    async def read(self, n: int) -> bytes: ...


class StdinReader:
    """Blocking reads of stdin on a thread of their own (never one of the server's workers), by
    the chunk that is there: what has arrived is then served without going back to the thread,
    so messages that came together are handled together, in one turn of the event loop. (Read
    line by line, each line a trip to the thread and back, a burst of edits was handled over many
    turns, and on a loaded machine the debounce could run out between two edits of one burst.)"""

    def __init__(self, stream: BinaryIO) -> None:
        self.stream = stream
        self.buffer = bytearray()
        self.executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="dcml-stdin")

    def _some(self) -> bytes:
        read1 = getattr(self.stream, "read1", None)
        return read1(CHUNK) if read1 is not None else self.stream.readline(MAX_LINE)

    async def _fill(self) -> bool:
        chunk = await asyncio.get_running_loop().run_in_executor(self.executor, self._some)
        self.buffer += chunk
        return bool(chunk)

    async def readline(self) -> bytes:
        while True:
            end = self.buffer.find(b"\n", 0, MAX_LINE)
            if end >= 0:
                return self._take(end + 1)
            if len(self.buffer) >= MAX_LINE:
                return self._take(MAX_LINE)
            if not await self._fill():  # the end of the input: what is left, without a line break
                return self._take(len(self.buffer))

    async def read(self, n: int) -> bytes:
        if not self.buffer and n > 0:
            if n >= CHUNK:  # a large body: read at once, not chunk by chunk
                return await asyncio.get_running_loop().run_in_executor(self.executor, self.stream.read, n)
            await self._fill()
        return self._take(min(n, len(self.buffer)))

    def _take(self, size: int) -> bytes:
        data = bytes(self.buffer[:size])
        del self.buffer[:size]
        return data

    def close(self) -> None:
        self.executor.shutdown(wait=False, cancel_futures=True)


class PipeReader(StdinReader):
    """Stdin read on the event loop itself, when it is a pipe or a socket (POSIX): the loop waits
    for it in its own `select`, and reads what has arrived once it is readable (`read1`: one read
    of the descriptor, which then does not block). A message then wakes one thread, the loop,
    instead of the reader's thread and then the loop: on a loaded machine each wake-up waits for
    a core (measured in bench/README.md). Elsewhere (a file, a terminal, Windows) `StdinReader`."""

    def __init__(self, stream: BinaryIO, fd: int) -> None:
        super().__init__(stream)
        self.fd = fd

    async def _fill(self) -> bool:
        loop = asyncio.get_running_loop()
        readable = loop.create_future()
        loop.add_reader(self.fd, lambda: readable.done() or readable.set_result(None))
        try:
            await readable
        finally:
            loop.remove_reader(self.fd)
        chunk = self._some()
        self.buffer += chunk
        return bool(chunk)

    async def read(self, n: int) -> bytes:
        if not self.buffer and n > 0:
            await self._fill()  # a large body comes in chunks: the framer asks for the rest
        return self._take(min(n, len(self.buffer)))


def stdin_reader(stream: BinaryIO) -> StdinReader:
    """The reader for the server's stdin: on the loop for a pipe or a socket, else on a thread."""
    try:
        mode = os.fstat(stream.fileno()).st_mode
    except (OSError, AttributeError, ValueError):  # (io.UnsupportedOperation is an OSError)
        return StdinReader(stream)
    if os.name == "posix" and hasattr(stream, "read1") and (stat.S_ISFIFO(mode) or stat.S_ISSOCK(mode)):
        return PipeReader(stream, stream.fileno())
    return StdinReader(stream)


class TcpReader:
    """An asyncio stream, with an over-long line given back in pieces instead of raising."""

    def __init__(self, stream: asyncio.StreamReader) -> None:
        self.stream = stream

    async def readline(self) -> bytes:
        try:
            return await self.stream.readline()
        except ValueError:  # longer than the stream's limit: asyncio dropped it; so do we
            return b"\x00"

    async def read(self, n: int) -> bytes:
        return await self.stream.read(n)


class Framer:
    """Lines and bodies from a reader, with bytes that can be given back (`unread`)."""

    def __init__(self, reader: Reader) -> None:
        self.reader = reader
        self.pending = b""

    def unread(self, data: bytes) -> None:
        self.pending = data + self.pending

    async def readline(self) -> bytes:
        if self.pending:
            end = self.pending.find(b"\n")
            if end >= 0:
                line, self.pending = self.pending[: end + 1], self.pending[end + 1 :]
                return line
            line, self.pending = self.pending, b""
            return line + await self.reader.readline()
        return await self.reader.readline()

    async def read(self, n: int) -> bytes:
        parts = [self.pending[:n]]
        self.pending = self.pending[n:]
        got = len(parts[0])
        while got < n:
            chunk = await self.reader.read(n - got)
            if not chunk:
                break
            parts.append(chunk)
            got += len(chunk)
        return b"".join(parts)


async def read_length(framer: Framer, refused) -> int | None:
    """The Content-Length of the next message (its headers read), or None at the end of input."""
    length: int | None = None
    while True:
        line = await framer.readline()
        if not line:
            return None
        if not line.strip():
            if length is not None:
                return length
            continue  # blank lines between messages, or the end of headers we did not accept
        match = _LENGTH.search(line)
        if match is None:
            if not _OTHER_HEADER.match(line):
                log.warning("skipped %d bytes that are not a message header", len(line))
            continue
        if match.start() and line[: match.start()].strip():
            log.warning("skipped %d stray bytes before a Content-Length header", match.start())
        value = match.group(1).strip()
        if not value.isdigit():
            log.warning("ignored a Content-Length header that is not a number: %r", value[:40].decode("latin-1"))
            length = None
            continue
        size = int(value)
        if size > MAX_BODY:
            refused(size)
            length = None
            continue
        length = size


def resynchronise(framer: Framer, body: bytes) -> None:
    """After a body that did not parse: the next message may start inside it."""
    match = _LENGTH.search(body, 1)
    if match is not None:
        framer.unread(body[match.start() :])


def parse(framer: Framer, body: bytes) -> tuple[Any, str | None]:
    """(the JSON value, None) or (None, why it is not JSON). Bytes after the value go back to the framer."""
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as e:
        resynchronise(framer, body)
        return None, f"the message is not UTF-8: {e}"
    try:
        value, end = _decoder.raw_decode(text, _SPACE.match(text).end())
    except json.JSONDecodeError as e:
        resynchronise(framer, body)
        return None, f"the message is not JSON: {e}"
    rest = text[end:].lstrip()
    if rest:
        log.warning("a Content-Length was %d bytes too long; reading them as the next message", len(rest.encode()))
        framer.unread(rest.encode("utf-8"))
    return value, None


def send_error(protocol, msg_id: Any, code: int, message: str) -> None:
    """An error response, also with id null (which pygls' response type leaves out)."""
    protocol._send_data({"jsonrpc": "2.0", "id": msg_id, "error": {"code": code, "message": message}})


async def run(stop_event: threading.Event, reader: Reader, protocol, error_handler=None) -> None:
    """The message loop: pygls' `run_async`, with the framing above."""
    framer = Framer(reader)

    def refused(size: int) -> None:
        text = f"dcml-lsp: refused a message of {size} bytes (over the {MAX_BODY_TEXT} limit); it is skipped"
        log.error(text)
        try:
            protocol.notify(
                types.WINDOW_SHOW_MESSAGE, types.ShowMessageParams(type=types.MessageType.Error, message=text)
            )
        except Exception:
            log.debug("could not tell the client about the refused message")

    while not stop_event.is_set():
        length = await read_length(framer, refused)
        if length is None:
            break
        body = await framer.read(length)
        if len(body) < length:
            log.warning("the input ended inside a message (%d of %d bytes)", len(body), length)
            break
        value, problem = parse(framer, body)
        if problem is not None:
            log.warning("%s", problem)
            send_error(protocol, None, PARSE_ERROR, problem)
            continue
        try:
            message = protocol.structure_message(value) if isinstance(value, dict) else value
            protocol.handle_message(message)
        except Exception as exc:
            log.exception("Unable to handle message")
            if error_handler:
                error_handler(exc, JsonRpcException)


def serve_stdio(server, stdin: BinaryIO | None = None, stdout: BinaryIO | None = None) -> None:
    """`LanguageServer.start_io` with this reader."""
    server._stop_event = threading.Event()
    reader = stdin_reader(stdin or sys.stdin.buffer)
    server.protocol.set_writer(StdoutWriter(stdout or sys.stdout.buffer))
    try:
        asyncio.run(run(server._stop_event, reader, server.protocol, server.report_server_error))
    except BrokenPipeError:
        log.error("the connection to the client is lost; shutting down")
    except (KeyboardInterrupt, SystemExit):
        pass
    finally:
        reader.close()
        server.shutdown()


def serve_tcp(server, host: str, port: int) -> None:
    """`LanguageServer.start_tcp` with this reader: one client, then the server ends."""
    server._stop_event = stop_event = threading.Event()

    async def connection(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        server.protocol.set_writer(writer)
        try:
            await run(stop_event, TcpReader(reader), server.protocol, server.report_server_error)
        finally:
            server.shutdown()

    async def listen() -> None:
        server._server = await asyncio.start_server(connection, host, port)
        async with server._server:
            try:
                await server._server.serve_forever()
            except asyncio.CancelledError:
                log.debug("the TCP server was closed")

    with contextlib.suppress(KeyboardInterrupt, SystemExit, asyncio.CancelledError):
        asyncio.run(listen())
