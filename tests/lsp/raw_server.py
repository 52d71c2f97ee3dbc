"""`dcml-lsp --stdio` as a subprocess spoken to in raw bytes, for framing and lifecycle tests that no
well-behaved client could produce. Replies are read on a thread, so a server that goes deaf makes a
test fail after a timeout instead of hanging it."""

from __future__ import annotations

import contextlib
import json
import queue
import subprocess
import sys
import threading
from typing import Any

SERVER = [sys.executable, "-m", "dcml.lsp", "--stdio"]
TIMEOUT = 20


class RawServer:
    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen(
            [*SERVER, *args], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE
        )
        self.inbox: queue.Queue[dict[str, Any] | None] = queue.Queue()
        self.notifications: list[dict[str, Any]] = []
        threading.Thread(target=self._read, daemon=True).start()

    # -- writing ------------------------------------------------------------------------------
    def write(self, data: bytes) -> None:
        self.proc.stdin.write(data)
        self.proc.stdin.flush()

    def send(self, message: dict[str, Any] | bytes, length: int | None = None) -> None:
        """One framed message; `length` overrides the Content-Length (to lie about it)."""
        body = message if isinstance(message, bytes) else json.dumps(message).encode()
        self.write(b"Content-Length: %d\r\n\r\n" % (len(body) if length is None else length) + body)

    def notify(self, method: str, params: Any = None) -> None:
        self.send({"jsonrpc": "2.0", "method": method, "params": params})

    # -- reading ------------------------------------------------------------------------------
    def _read(self) -> None:
        out = self.proc.stdout
        try:
            while True:
                length = None
                while True:
                    line = out.readline()
                    if not line:
                        return
                    if line in (b"\r\n", b"\n"):
                        break
                    name, _, value = line.partition(b":")
                    if name.strip().lower() == b"content-length":
                        length = int(value)
                self.inbox.put(json.loads(out.read(length)))
        finally:
            self.inbox.put(None)

    def receive(self, timeout: float = TIMEOUT) -> dict[str, Any]:
        """The next response (requests from the server are answered with null, notifications kept)."""
        while True:
            message = self.inbox.get(timeout=timeout)
            if message is None:
                raise EOFError("the server closed its output")
            if "method" not in message:
                return message
            if "id" in message:
                self.send({"jsonrpc": "2.0", "id": message["id"], "result": None})
            else:
                self.notifications.append(message)

    def request(self, msg_id: Any, method: str, params: Any = None) -> dict[str, Any]:
        self.send({"jsonrpc": "2.0", "id": msg_id, "method": method, "params": params})
        return self.response(msg_id)

    def response(self, msg_id: Any) -> dict[str, Any]:
        while True:
            message = self.receive()
            if message.get("id") == msg_id:
                return message

    def initialize(self, msg_id: Any = "init", root_uri: str | None = None) -> dict[str, Any]:
        reply = self.request(msg_id, "initialize", {"processId": None, "rootUri": root_uri, "capabilities": {}})
        self.notify("initialized", {})
        return reply

    # -- ending -------------------------------------------------------------------------------
    def wait(self, timeout: float = TIMEOUT) -> int:
        return self.proc.wait(timeout=timeout)

    def stderr(self) -> str:
        return self.proc.stderr.read().decode(errors="replace")

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        for stream in (self.proc.stdin, self.proc.stdout, self.proc.stderr):
            with contextlib.suppress(OSError):
                stream.close()

    def __enter__(self) -> RawServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
