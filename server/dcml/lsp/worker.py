"""Long work off the event loop: a few daemon threads that run jobs in the order they were given
and hand each result back to the loop as an asyncio future.

Not a `ThreadPoolExecutor`: its threads are joined when the interpreter exits, so a formatting
job still running on a huge document would keep the server process alive after `exit`. (Stdin is
read by the event loop, or by a thread of its own, see `framing`, never by a worker: busy workers
never delay the next message.) The slow stages of a model (`DcmlServer.fact`) run here too."""

from __future__ import annotations

import asyncio
import gc
import logging
import queue
import threading
from collections.abc import Callable
from typing import Any

log = logging.getLogger("dcml.lsp")

_Job = tuple[asyncio.AbstractEventLoop, asyncio.Future, Callable[..., Any], tuple[Any, ...]]


class Worker:
    def __init__(self, threads: int = 2) -> None:
        self._jobs: queue.SimpleQueue[_Job] = queue.SimpleQueue()
        self._size = threads
        self._threads: list[threading.Thread] = []
        self._start_lock = threading.Lock()

    def submit(self, fn: Callable[..., Any], *args: Any) -> asyncio.Future:
        """Run `fn(*args)` on a worker thread; call on the event loop. Cancelling the returned
        future before the job starts skips it."""
        loop = asyncio.get_running_loop()
        future = loop.create_future()
        self._jobs.put((loop, future, fn, args))
        self._grow()
        return future

    def _grow(self) -> None:
        with self._start_lock:
            if len(self._threads) < self._size:
                thread = threading.Thread(target=self._run, name=f"dcml-worker-{len(self._threads)}", daemon=True)
                self._threads.append(thread)
                thread.start()

    def _run(self) -> None:
        while True:
            loop, future, fn, args = self._jobs.get()
            if future.cancelled():  # cancelled while queued: not worth starting
                continue
            collecting = gc.isenabled()
            gc.disable()  # a full collection over a big document's objects holds the GIL for seconds
            try:
                result = fn(*args)
            except BaseException as exc:  # handed to the awaiting handler, which reports it
                _deliver(loop, future, None, exc)
            else:
                _deliver(loop, future, result, None)
            finally:
                if collecting:
                    gc.enable()
            del loop, future, fn, args  # hold nothing of a finished job while waiting for the next


def _deliver(loop: asyncio.AbstractEventLoop, future: asyncio.Future, result: Any, exc: BaseException | None) -> None:
    if isinstance(exc, StopIteration):  # a future cannot hold one
        exc = RuntimeError(f"background job raised {exc!r}")

    def settle() -> None:
        if future.done():  # cancelled meanwhile
            return
        if exc is not None:
            future.set_exception(exc)
        else:
            future.set_result(result)

    try:
        loop.call_soon_threadsafe(settle)
    except RuntimeError:  # the loop is closed: the server is going away
        log.debug("a background result arrived after the event loop closed")
