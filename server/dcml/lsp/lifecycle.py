"""The LSP session's life: which messages the server takes before `initialize`, while running and
after `shutdown`, and the exit code that `exit` ends the process with.

- Before `initialize`: requests are answered with ServerNotInitialized, notifications are dropped
  (except `exit`).
- `initialize` a second time is an InvalidRequest.
- After `shutdown`: requests are answered with InvalidRequest, notifications dropped (except `exit`).
- `exit` ends the process with 0 after `shutdown`, else with 1.
- Anything that is not a JSON-RPC 2.0 message (a number, an array, an object without `jsonrpc`)
  is an InvalidRequest, answered with its id when it has one, else with id null.

pygls answers none of these: it drops them, and the client waits for ever.
"""

from __future__ import annotations

import logging
from typing import Any

log = logging.getLogger("dcml.lsp")

SERVER_NOT_INITIALIZED = -32002
INVALID_REQUEST = -32600


class Lifecycle:
    def __init__(self) -> None:
        self.initialized = False  # an `initialize` request was taken
        self.shut_down = False
        #: Set by `exit`; None while the session runs (or when the input just ended).
        self.exit_code: int | None = None

    def refusal(self, message: Any, malformed: bool = False) -> tuple[Any, int, str] | bool | None:
        """What to do with a message: None to handle it, False to drop it silently, or
        (id, error code, message) to answer it with an error instead of handling it. A `malformed`
        `initialize` (answered with InvalidParams) leaves the server uninitialized."""
        if getattr(message, "jsonrpc", None) != "2.0":
            return self._not_a_message(message)
        method = getattr(message, "method", None)
        is_request = method is not None and getattr(message, "id", None) is not None
        if method == "exit":
            self.exit_code = 0 if self.shut_down else 1
            return None
        if method is None:  # a response to one of our requests
            return False if self.shut_down else None
        if self.shut_down:
            if is_request:
                return message.id, INVALID_REQUEST, f"the server is shut down: only `exit` is accepted, not {method}"
            log.info("dropped %s after shutdown", method)
            return False
        if not self.initialized:
            if method == "initialize":
                self.initialized = is_request and not malformed
                return None
            if is_request:
                text = f"the server is not initialized: send `initialize` before {method}"
                return message.id, SERVER_NOT_INITIALIZED, text
            log.info("dropped %s before initialize", method)
            return False
        if method == "initialize" and is_request:
            return message.id, INVALID_REQUEST, "`initialize` may be sent only once"
        if method == "shutdown" and is_request:
            self.shut_down = True
        return None

    @staticmethod
    def _not_a_message(message: Any) -> tuple[Any, int, str] | bool:
        if isinstance(message, dict):
            if "method" not in message and ("result" in message or "error" in message):
                log.warning("dropped a response without `jsonrpc: 2.0`")
                return False
            msg_id = message.get("id")
            msg_id = msg_id if isinstance(msg_id, int | str) and not isinstance(msg_id, bool) else None
            return msg_id, INVALID_REQUEST, 'not a JSON-RPC 2.0 message (it needs "jsonrpc": "2.0" and a method)'
        return None, INVALID_REQUEST, f"not a JSON-RPC message: expected an object, not {type(message).__name__}"
