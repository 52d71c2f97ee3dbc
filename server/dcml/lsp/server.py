"""The language server: pygls wiring, the protocol's robustness fixes, and the feature modules.

Every handler starts on the event loop, in message order, so a request always sees every edit that
came before it. Long work (analysis, semantic tokens, symbols, folding, formatting, diagnostics)
then runs on a worker thread from a snapshot of the document taken there (see `offloaded`), so
hover and completion stay answered meanwhile. Analysis is lazy (the first request or the debounced
diagnostics after an edit do it) and incremental (one `Analyzer` per document). A model's slower
stages (lowered, analysed: see `dcml.language.facts`) are asked for with `DcmlServer.fact`, which
answers at once, with the result or `PENDING`, and computes on a worker.
"""

from __future__ import annotations

import asyncio
import functools
import logging
import threading
import traceback
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Any, TypeVar

from lsprotocol import types
from pygls.capabilities import get_capability
from pygls.exceptions import JsonRpcException, JsonRpcInvalidParams
from pygls.lsp.server import LanguageServer
from pygls.protocol import LanguageServerProtocol, lsp_method

from .. import __version__
from ..language import facts
from ..language.model import Model
from . import framing
from .documents import DocumentStore, OpenDocument
from .lifecycle import Lifecycle
from .settings import Settings
from .worker import Worker

log = logging.getLogger("dcml.lsp")
#: LSP's RequestCancelled.
REQUEST_CANCELLED = -32800
F = TypeVar("F", bound=Callable[..., Any])


class RequestFailed(JsonRpcException):
    """LSP's RequestFailed: the request was valid but cannot be carried out (the message says why)."""

    CODE = -32803
    MESSAGE = "Request failed"


class ContentModified(JsonRpcException):
    """LSP's ContentModified: the document changed while the answer was computed, so the answer
    (an edit) no longer fits it; the client asks again."""

    CODE = -32801
    MESSAGE = "Content modified"


class Cancelled(Exception):
    """Raised by background work that saw its request cancelled: nobody wants the answer."""


@dataclass
class Background:
    """The long part of a request, for a worker thread (see `offloaded`).

    `work(cancelled)` computes the answer from what the handler captured on the event loop (a
    document snapshot), checking `cancelled()` between its stages. `stale()`, asked on the loop
    once the answer is ready, tells that it no longer applies (ContentModified is answered);
    `finish(answer)`, also on the loop, turns it into the reply (and may log or notify)."""

    work: Callable[[Callable[[], bool]], Any]
    stale: Callable[[], bool] | None = None
    finish: Callable[[Any], Any] | None = None


class _Malformed:
    """A request whose params did not match the method's type: answered with InvalidParams."""

    jsonrpc = "2.0"

    def __init__(self, msg_id: Any, method: str, reason: str) -> None:
        self.id, self.method, self.reason = msg_id, method, reason


class _BadAnswer:
    """A response to the server's own request whose result did not match the request's type."""

    def __init__(self, msg_id: Any, reason: str) -> None:
        self.id, self.reason = msg_id, reason


class DcmlProtocol(LanguageServerProtocol):
    """pygls' protocol, with the session's lifecycle rules (see `lifecycle`), malformed requests
    answered (pygls drops them, leaving the client waiting) and the text document store replaced
    by ours (see `documents`)."""

    _server: DcmlServer

    def __init__(self, server, converter) -> None:
        super().__init__(server, converter)
        self.lifecycle = Lifecycle()
        #: Requests that answer a $/cancelRequest themselves (request id → how to stop it): the
        #: motion commands, a cancelled plan answering with its best path (see `motion`).
        self.stoppable: dict[Any, Callable[[], None]] = {}

    def structure_message(self, data: dict[str, Any]):
        try:
            return super().structure_message(data)
        except JsonRpcException as exc:
            cause = exc.__cause__ or exc
            reason = str(cause).splitlines()[0] if str(cause) else type(cause).__name__
            if isinstance(data, dict) and "id" in data and isinstance(data.get("method"), str):
                return _Malformed(data["id"], data["method"], reason)
            if isinstance(data, dict) and "id" in data and "method" not in data:
                return _BadAnswer(data["id"], reason)
            raise

    def handle_message(self, message):
        if isinstance(message, _BadAnswer):
            # an answer to one of our requests that does not fit its type (e.g. `null` for
            # window/showDocument): the request fails, instead of waiting for ever
            future = self._request_futures.pop(message.id, None)
            log.info("the client's answer to request %s does not fit its type: %s", message.id, message.reason)
            if future is not None and not future.done():
                future.set_exception(JsonRpcException(f"the client's answer does not fit its type: {message.reason}"))
            return
        verdict = self.lifecycle.refusal(message, malformed=isinstance(message, _Malformed))
        if verdict is False:
            return
        if verdict is not None:
            msg_id, code, text = verdict
            log.warning("refused: %s", text)
            framing.send_error(self, msg_id, code, text)
            return
        if isinstance(message, _Malformed):
            log.warning("malformed params for %s: %s", message.method, message.reason)
            error = JsonRpcInvalidParams(f"invalid params for {message.method}: {message.reason}")
            self._send_response(message.id, error=error.to_response_error())
            return
        super().handle_message(message)

    @lsp_method(types.INITIALIZE)
    def lsp_initialize(self, params: types.InitializeParams):
        result = yield from super().lsp_initialize(params)
        self._server.on_initialize(params, result)
        return result

    @lsp_method(types.TEXT_DOCUMENT_DID_OPEN)
    def lsp_text_document__did_open(self, params: types.DidOpenTextDocumentParams):
        if (handler := self.fm.features.get(types.TEXT_DOCUMENT_DID_OPEN)) is not None:
            yield handler, (params,), None

    @lsp_method(types.TEXT_DOCUMENT_DID_CHANGE)
    def lsp_text_document__did_change(self, params: types.DidChangeTextDocumentParams):
        if (handler := self.fm.features.get(types.TEXT_DOCUMENT_DID_CHANGE)) is not None:
            yield handler, (params,), None

    @lsp_method(types.TEXT_DOCUMENT_DID_CLOSE)
    def lsp_text_document__did_close(self, params: types.DidCloseTextDocumentParams):
        if (handler := self.fm.features.get(types.TEXT_DOCUMENT_DID_CLOSE)) is not None:
            yield handler, (params,), None

    def _handle_cancel_notification(self, msg_id):
        stop = self.stoppable.get(msg_id)
        if stop is None:
            super()._handle_cancel_notification(msg_id)
        else:
            stop()

    def _send_handler_result(self, future, *, msg_id):
        error = None if future.cancelled() else future.exception()
        if isinstance(error, JsonRpcException) and error.code == REQUEST_CANCELLED:
            # a cancellation is the client's own wish: answered, with one log line, not a traceback
            # on stderr per request (a hundred queued requests cancelled at once)
            self._request_futures.pop(msg_id, None)
            log.info("request %s: %s", msg_id, error)
            self._send_response(msg_id, error=error.to_response_error())
            return
        super()._send_handler_result(future, msg_id=msg_id)

    # -- bookkeeping of running handlers (see `offloaded`) -------------------------------------
    def _execute_handler(self, msg_id, handler, callback, args=None, kwargs=None):
        super()._execute_handler(msg_id, handler, callback, args, kwargs)
        future = self._request_futures.get(msg_id)
        if future is not None:
            # pygls forgets a request's future when it answers, but never a notification's nor
            # that of a step a generator handler yields to: one future left per didChange, for ever
            future.add_done_callback(functools.partial(self._forget, msg_id))

    def _forget(self, msg_id: Any, future: Any) -> None:
        if self._request_futures.get(msg_id) is future:
            del self._request_futures[msg_id]

    @lsp_method(types.SHUTDOWN)
    def lsp_shutdown(self, *args):
        if (handler := self.fm.features.get(types.SHUTDOWN)) is not None:
            yield handler, args, None
        current = self.msg_id
        # as pygls does, but over a copy: a cancelled request's answer removes it from the table
        for msg_id, future in list(self._request_futures.items()):
            if msg_id != current and not future.done():
                future.cancel()
        self._server.analyses.shut_down()
        self._shutdown = True


class DcmlServer(LanguageServer):
    def __init__(self) -> None:
        super().__init__("dcml-lsp", __version__, protocol_cls=DcmlProtocol, max_workers=4)
        from .analyses import Analyses  # (import this module)
        from .diagnostics import Publisher

        self.documents = DocumentStore()
        self.settings = Settings()
        #: Settings from `initializationOptions`: the base that the configuration section overrides.
        self.initial_settings = self.settings
        self.publisher = Publisher(self)
        #: Each model's control analysis, asked for after its diagnostics (see `analyses`).
        self.analyses = Analyses(self)
        #: Threads for long work (analysis, tokens, symbols, formatting of big documents).
        self.worker = Worker()
        #: The thread of the slow model stages (`fact`): a control analysis that takes seconds never
        #: holds up the diagnostics, tokens or formatting waiting for `worker`.
        self.stage_worker = Worker(threads=1)
        #: (model text, stage) → the worker's future and its "dropped" flag, for the stages `fact`
        #: has scheduled
        self._facts_running: dict[tuple[str, str], tuple[asyncio.Future, threading.Event]] = {}
        #: "push" (publishDiagnostics) or "pull" (the client asks with textDocument/diagnostic).
        self.diagnostic_mode = "push"

    # -- transports (framing and exit code: see `framing` and `lifecycle`) -----------------------
    def start_io(self, stdin=None, stdout=None) -> None:
        framing.serve_stdio(self, stdin, stdout)

    def start_tcp(self, host: str, port: int) -> None:
        framing.serve_tcp(self, host, port)

    @property
    def exit_code(self) -> int:
        """The process's exit code: 1 when the client sent `exit` without `shutdown`, else 0."""
        return self.protocol.lifecycle.exit_code or 0

    # -- capabilities -------------------------------------------------------------------------
    def on_initialize(self, params: types.InitializeParams, result: types.InitializeResult) -> None:
        encoding = self.workspace.position_encoding or "utf-16"
        self.documents.encoding = str(getattr(encoding, "value", encoding))
        pull = get_capability(self.client_capabilities, "text_document.diagnostic", None) is not None
        self.diagnostic_mode = "pull" if pull else "push"
        if params.initialization_options is not None:
            self.initial_settings = Settings.from_json(params.initialization_options)
            self.settings = self.initial_settings

    def capability(self, path: str, default: Any = None) -> Any:
        try:
            return get_capability(self.client_capabilities, path, default)
        except Exception:  # before initialize, or a capability pygls does not know
            return default

    # -- documents ----------------------------------------------------------------------------
    def document(self, uri: str) -> OpenDocument | None:
        return self.documents.get(uri)

    # -- long work off the event loop ------------------------------------------------------------
    def current_request(self) -> Future | None:
        """pygls' future of the request being handled (cancelled by $/cancelRequest)."""
        msg_id = self.protocol.msg_id
        return None if msg_id is None else self.protocol._request_futures.get(msg_id)

    async def background(self, job: Background, name: str, default: Any, request: Future | None) -> Any:
        """Run `job` on a worker thread; the answer of the request it belongs to."""
        if request is not None and request.cancelled():
            return None
        future = self.worker.submit(job.work, request.cancelled if request is not None else never)
        if request is not None:  # a cancelled request's job is dropped if it has not started yet
            request.add_done_callback(lambda done: future.cancel() if done.cancelled() else None)
        try:
            result = await future
        except (JsonRpcException, Cancelled, asyncio.CancelledError):
            raise
        except Exception:
            self.log_exception(name)
            return default() if callable(default) else default
        if job.stale is not None and job.stale():
            raise ContentModified(f"the document changed while {name} ran: ask again")
        return result if job.finish is None else job.finish(result)

    def fact(
        self,
        model: Model,
        stage: str,
        on_ready: Callable[[Any], Any] | None = None,
        on_failed: Callable[[BaseException], Any] | None = None,
    ) -> Any:
        """A model's `stage` (see `dcml.language.facts`) if it is ready, else `PENDING` after
        scheduling it on the stages' worker thread (once per model text and stage, however often
        asked); `on_ready(result)` (or `on_failed(exception)`) then runs on the event loop when it
        is done. Call on the event loop: slow stages (lowering with SymPy, analysis) never run on
        it. The model is one of an `Analyzer`'s (it carries its text, the key)."""
        ready = facts.peek(model, stage)
        if ready is not facts.PENDING:
            return ready
        key = (model.text, stage)
        running = self._facts_running.get(key)
        if running is None:
            dropped = threading.Event()
            future = self.stage_worker.submit(_compute_fact, model, stage, dropped)
            self._facts_running[key] = future, dropped
            future.add_done_callback(lambda done: self._fact_done(key, stage, done))
        else:
            future = running[0]
        if on_ready is not None or on_failed is not None:
            future.add_done_callback(functools.partial(self._fact_ready, on_ready, on_failed))
        return facts.PENDING

    def fact_scheduled(self, text: str, stage: str) -> bool:
        """Whether `fact` has scheduled this stage of the model with this text and it is not done."""
        return (text, stage) in self._facts_running

    def drop_fact(self, text: str, stage: str) -> None:
        """Nobody wants the model with this text any more (an edit replaced it everywhere): its
        facts are forgotten, and this stage's computation is skipped if still queued, or not kept
        if already running."""
        running = self._facts_running.pop((text, stage), None)
        if running is not None:
            running[1].set()
            running[0].cancel()
        facts.FACTS.discard(text)

    def _fact_ready(
        self,
        on_ready: Callable[[Any], Any] | None,
        on_failed: Callable[[BaseException], Any] | None,
        future: asyncio.Future,
    ) -> None:
        if future.cancelled():
            return
        try:
            if future.exception() is not None:
                if on_failed is not None:
                    on_failed(future.exception())
            elif on_ready is not None:
                on_ready(future.result())
        except Exception:
            self.log_exception("a stage's on_ready")

    def _fact_done(self, key: tuple[str, str], stage: str, future: asyncio.Future) -> None:
        if (running := self._facts_running.get(key)) is not None and running[0] is future:
            del self._facts_running[key]
        if not future.cancelled() and future.exception() is not None:
            log.info("stage %s failed: %s", stage, future.exception())

    # -- logging --------------------------------------------------------------------------------
    def log(self, message: str, kind: types.MessageType = types.MessageType.Log) -> None:
        try:
            self.window_log_message(types.LogMessageParams(type=kind, message=message))
        except Exception:  # no transport (tests, shutdown)
            log.debug("could not send log message: %s", message)

    def log_exception(self, where: str) -> None:
        text = traceback.format_exc()
        log.error("%s failed:\n%s", where, text)
        self.log(f"dcml-lsp: {where} failed (please report this):\n{text}", types.MessageType.Error)

    def report_server_error(self, error: Exception, source) -> None:
        # pygls shows these to the user as a popup; a log line is enough and never disrupts editing
        if getattr(error, "code", None) == REQUEST_CANCELLED:  # the user asked for it, not a fault
            log.info("cancelled: %s", error)
            return
        log.error("server error (%s): %s", getattr(source, "__name__", source), error)
        self.log(f"dcml-lsp: {error}", types.MessageType.Error)


def _compute_fact(model: Model, stage: str, dropped: threading.Event) -> Any:
    """A stage, on the stages' thread; not computed, or not kept (nor the stages it asked for),
    once `drop_fact` dropped it."""
    if dropped.is_set():
        return None
    value = facts.get(model, stage)
    if dropped.is_set():
        facts.FACTS.discard(model.text)
    return value


def guarded(default: Any = None) -> Callable[[F], F]:
    """Turn an unexpected exception in a handler into a logged error and a neutral answer
    (`default`), so that no bug in one feature ever reaches the client as a failure. Deliberate
    protocol errors (JsonRpcException) and cancellation pass through."""

    def wrap(fn: F) -> F:
        if asyncio.iscoroutinefunction(fn):

            @functools.wraps(fn)
            async def run_async(ls: DcmlServer, *args: Any) -> Any:
                try:
                    return await fn(ls, *args)
                except (JsonRpcException, asyncio.CancelledError):
                    raise
                except Exception:
                    ls.log_exception(fn.__name__)
                    return default() if callable(default) else default

            return run_async  # type: ignore[return-value]

        @functools.wraps(fn)
        def run(ls: DcmlServer, *args: Any) -> Any:
            try:
                return fn(ls, *args)
            except JsonRpcException:
                raise
            except Exception:
                ls.log_exception(fn.__name__)
                return default() if callable(default) else default

        return run  # type: ignore[return-value]

    return wrap


def never() -> bool:
    """A `cancelled` for work that no request waits for."""
    return False


def offloaded(default: Any = None) -> Callable[[F], F]:
    """`guarded`, for handlers with long work. The handler runs on the event loop in message order,
    so it sees every edit sent before its request, and returns its answer or a `Background` whose
    work then runs on a worker thread while other messages are handled (pygls runs a generator
    handler's steps as they come, and answers its request with the generator's return value)."""

    def wrap(fn: F) -> F:
        @functools.wraps(fn)
        def run(ls: DcmlServer, *args: Any) -> Any:
            try:
                outcome = fn(ls, *args)
            except JsonRpcException:
                raise
            except Exception:
                ls.log_exception(fn.__name__)
                return default() if callable(default) else default
            if not isinstance(outcome, Background):
                return outcome
            return (yield ls.background, (outcome, fn.__name__, default, ls.current_request()), None)

        return run  # type: ignore[return-value]

    return wrap


def create_server() -> DcmlServer:
    from . import (
        code_actions,
        commands,
        completion,
        configuration,
        diagnostics,
        hover,
        lenses,
        motion,
        navigation,
        symbols,
        sync,
        tokens,
        watched,
    )

    server = DcmlServer()
    for module in (
        sync,
        diagnostics,
        configuration,
        completion,
        hover,
        navigation,
        symbols,
        tokens,
        code_actions,
        lenses,
        commands,
        motion,
        watched,
    ):
        module.register(server)
    return server
