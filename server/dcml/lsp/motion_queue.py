"""The motion jobs' queue: at most `limit()` child processes at once (the setting
`motion.maxProcesses`), the other requests waiting in the order they came (FIFO).

A request that must wait is told how many are ahead of it (`on_wait`). A newer request with the
same key (command, document, model, scenario, output folder) takes the place in line of one that
is still waiting, which fails with `Superseded`; a waiting request that is withdrawn (cancelled)
leaves the line at once. Waiting costs nothing but a future: a hundred queued requests start no
process, so hover and completion are answered meanwhile. Everything here runs on the event loop."""

from __future__ import annotations

import asyncio
import contextlib
from collections import OrderedDict
from collections.abc import AsyncIterator, Callable, Hashable


class Superseded(Exception):
    """A newer request with the same key took this waiting one's place."""


class MotionQueue:
    def __init__(self, limit: Callable[[], int]) -> None:
        self._limit = limit
        #: Requests holding a turn (their child is starting, running or ending).
        self.running = 0
        self._waiting: OrderedDict[Hashable, asyncio.Future[None]] = OrderedDict()

    @property
    def waiting(self) -> int:
        return len(self._waiting)

    @contextlib.asynccontextmanager
    async def turn(
        self, key: Hashable, on_wait: Callable[[int], None], waiting: Callable[[asyncio.Future[None]], None]
    ) -> AsyncIterator[None]:
        """Hold one of the `limit()` turns for the body. `on_wait(ahead)` is called when the request
        has to wait; `waiting(future)` hands over the future it waits on, so that the caller can
        withdraw it (set an exception on it: raised here, the request leaves the line)."""
        await self._acquire(key, on_wait, waiting)
        try:
            yield
        finally:
            self.running -= 1
            self._pump()

    async def _acquire(self, key: Hashable, on_wait, waiting) -> None:
        if self.running < self._limit() and not self._waiting:
            self.running += 1
            return
        future: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        older = self._waiting.get(key)
        if older is not None and not older.done():
            older.set_exception(Superseded())
        self._waiting[key] = future  # an older one's key keeps its place in line
        waiting(future)
        on_wait(list(self._waiting).index(key) + self.running)
        try:
            await future
        except BaseException:
            if self._waiting.get(key) is future:
                del self._waiting[key]
            if future.done() and not future.cancelled() and future.exception() is None:
                self.running -= 1  # given a turn and cancelled at the same moment: pass it on
                self._pump()
            raise

    def _pump(self) -> None:
        while self._waiting and self.running < self._limit():
            _, future = self._waiting.popitem(last=False)
            if future.done():  # withdrawn or superseded, still in line
                continue
            self.running += 1
            future.set_result(None)
