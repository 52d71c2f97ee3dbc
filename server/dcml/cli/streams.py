"""The standard streams of a command, which may be closed (`>&-`), full (`>/dev/full`) or a pipe
whose reader went away (`| head`): each such problem becomes one line on standard error and exit
status 2, never a traceback and never Python's own complaint at exit. Ctrl-C (SIGINT) is one line
too, `PROG: interrupted`, and exit status 130 (128 + SIGINT, as a shell reports a killed command);
every file is written atomically, so an interrupted command leaves none half-written."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from collections.abc import Callable
from typing import TextIO

#: The exit status of an interrupted command: 128 + SIGINT.
INTERRUPTED = 130


class OutputError(Exception):
    """Standard output cannot be written: exit status 2."""


def write_out(text: str) -> None:
    """Write to standard output now (flushed, so a full disk or a broken pipe shows here)."""
    out = sys.stdout
    if out is None:
        raise OutputError("standard output is closed")
    try:
        out.write(text)
        out.flush()
    except OSError as e:
        raise OutputError(f"cannot write to standard output: {e.strerror or e}") from None


def require_stdout() -> None:
    """Fail before doing any work when the result could not be printed."""
    if sys.stdout is None:
        raise OutputError("standard output is closed")


def say(line: str) -> None:
    """One line on standard error, if it can be written at all (a failure there cannot be reported)."""
    err = sys.stderr
    if err is None:  # print(file=None) would write to standard output instead
        return
    try:
        err.write(line + "\n")
        err.flush()
    except OSError:
        _silence(err)


def run_guarded(prog: str, run: Callable[[], int]) -> int:
    """Run a command; an unwritable standard output gives `prog: error: …` and status 2, Ctrl-C
    `prog: interrupted` and status 130. Both output streams are flushed here, so nothing is left to
    fail when the interpreter exits."""
    try:
        return _flushed(prog, run)
    except KeyboardInterrupt:
        return interrupted(prog)


def interrupted(prog: str) -> int:
    """The one line and the status of a command stopped by Ctrl-C (what it printed is dropped); a
    second Ctrl-C while the interpreter exits is ignored, so that it cannot print a traceback."""
    with contextlib.suppress(ValueError, OSError):  # ValueError: not the main thread
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.stdout is not None:
        _silence(sys.stdout)
    say(f"{prog}: interrupted")
    return INTERRUPTED


def _flushed(prog: str, run: Callable[[], int]) -> int:
    try:
        status = run()
        if sys.stdout is not None:
            try:
                sys.stdout.flush()
            except OSError as e:
                raise OutputError(f"cannot write to standard output: {e.strerror or e}") from None
    except OutputError as e:
        if sys.stdout is not None:
            _silence(sys.stdout)
        say(f"{prog}: error: {e}")
        status = 2
    if sys.stderr is not None:
        try:
            sys.stderr.flush()
        except OSError:
            _silence(sys.stderr)
    return status


def _silence(stream: TextIO) -> None:
    """Point the stream's descriptor at /dev/null, as the Python documentation advises for a broken
    pipe: what is still buffered is then dropped instead of failing again at exit."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, stream.fileno())
        finally:
            os.close(devnull)
