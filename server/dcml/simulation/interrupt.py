"""Ctrl-C during one long C call. Python runs its signal handlers only between bytecodes, so a
native simulation of minutes ignored Ctrl-C to its end; and a KeyboardInterrupt raised inside a
ctypes callback is printed and lost. So while the call runs, `Deferred` puts a handler in place that
only records the signal (by calling the handler that was there: the default one raises, and that
exception is kept); the C code asks `pending` through a callback at intervals (Python runs the
handler as the callback starts) and returns early; leaving the block raises what was kept.

Only on the main thread (where Python runs signal handlers) and only when the handler there is a
Python callable (not SIG_IGN or SIG_DFL); elsewhere `active` is False and nothing changes.
"""

from __future__ import annotations

import signal
import threading
from typing import Any


class Deferred:
    def __init__(self) -> None:
        self.active = False
        self.previous: Any = None
        self.error: BaseException | None = None

    @property
    def pending(self) -> bool:
        return self.error is not None

    def __enter__(self) -> Deferred:
        if threading.current_thread() is threading.main_thread():
            previous = signal.getsignal(signal.SIGINT)
            if callable(previous):
                self.previous = previous
                signal.signal(signal.SIGINT, self._handle)
                self.active = True
        return self

    def _handle(self, signum: int, frame: Any) -> None:
        try:
            self.previous(signum, frame)
        except BaseException as error:  # KeyboardInterrupt from the default handler, kept for the exit
            self.error = error

    def __exit__(self, kind: Any, value: Any, traceback: Any) -> None:
        if self.active:
            signal.signal(signal.SIGINT, self.previous)
            self.active = False
        if self.error is not None and kind is None:
            raise self.error
