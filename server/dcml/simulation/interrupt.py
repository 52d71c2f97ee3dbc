"""Ctrl-C during one long C call (a native simulation). Python runs its signal handlers only
between bytecodes, so a native run of minutes ignored Ctrl-C to its end.

The C code calls a Python callback at intervals (`asked`), and Python runs the pending signal
handler as that callback starts: the default handler raises KeyboardInterrupt there, which ctypes
cannot pass through C and hands to `sys.unraisablehook` instead. While the call runs, `InterruptWatch` is that
hook: it keeps the KeyboardInterrupt (anything else goes to the hook that was there); the next
callback answers "stop", the C returns early, and leaving the block raises what was kept. Nothing
is changed before the call (a short run costs nothing: no signal handler is replaced), and nothing
at all off the main thread, where Python runs no signal handlers.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable
from types import TracebackType
from typing import TYPE_CHECKING, TypeVar

if TYPE_CHECKING:
    from sys import UnraisableHookArgs

T = TypeVar("T")
_MAIN = threading.main_thread().ident
#: The watch of the native call running on the main thread, if one is.
_CURRENT: list[InterruptWatch | None] = [None]


def asked() -> int:
    """The C's question, "stop?": 1 once Ctrl-C came during the main thread's call."""
    watch = _CURRENT[0]
    return int(watch is not None and watch.error is not None and threading.get_ident() == _MAIN)


class InterruptWatch:
    def __init__(self) -> None:
        self.error: BaseException | None = None
        self.previous: Callable[[UnraisableHookArgs], object] | None = None
        self.active = False

    def _hook(self, unraisable: UnraisableHookArgs) -> None:
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            self.error = unraisable.exc_value
        else:
            self.previous(unraisable)

    def __enter__(self) -> InterruptWatch:
        if threading.get_ident() == _MAIN:
            self.previous, sys.unraisablehook = sys.unraisablehook, self._hook
            _CURRENT[0], self.active = self, True
        return self

    def __exit__(
        self, kind: type[BaseException] | None, value: BaseException | None, traceback: TracebackType | None
    ) -> None:
        if self.active:
            sys.unraisablehook, _CURRENT[0], self.active = self.previous, None, False
        if self.error is not None and kind is None:
            raise self.error.with_traceback(None)


def watched_call(function: Callable[..., T], *args: object) -> T:
    """`function(*args)` (a native call) inside an `InterruptWatch`, in one frame rather than three
    (the warm call's path, `dcml.simulation.warm`), the main thread's watch made once; off the main
    thread it is the call alone."""
    if threading.get_ident() != _MAIN:
        return function(*args)
    watch = _MAIN_WATCH
    if watch.active:  # a call inside a call (a signal handler's): a watch of its own
        with InterruptWatch():
            return function(*args)
    previous = sys.unraisablehook
    try:  # (set inside: a Ctrl-C between two of these lines still puts the hook back)
        watch.error, watch.previous, watch.active = None, previous, True
        sys.unraisablehook, _CURRENT[0] = _MAIN_HOOK, watch
        result = function(*args)
    finally:
        sys.unraisablehook, _CURRENT[0], watch.active = previous, None, False
    error, watch.error = watch.error, None
    if error is not None:
        raise error.with_traceback(None)
    return result


_MAIN_WATCH = InterruptWatch()
_MAIN_HOOK = _MAIN_WATCH._hook
