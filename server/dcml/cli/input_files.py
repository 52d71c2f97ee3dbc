"""Finding and reading the files a command was given.

Reading never blocks on a named pipe nobody writes to, and never takes more than `MAX_STREAM_BYTES`
from something that is not a regular file (`/dev/zero`, a pipe, standard input)."""

from __future__ import annotations

import errno
import os
import stat
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..outputs import kind

STDIN = "-"
#: The most read from a stream (a model is a few kilobytes; this only stops an endless input).
MAX_STREAM_BYTES = 16 * 1024 * 1024


class UsageError(Exception):
    """A problem with the command line or the files it names: exit status 2."""


@dataclass(frozen=True)
class Identity:
    """What says a file is still the one that was read (an edit changes one of these)."""

    device: int
    inode: int
    size: int
    mtime_ns: int

    @classmethod
    def of(cls, st: os.stat_result) -> Identity:
        return cls(st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


@dataclass(frozen=True)
class Source:
    path: str  # as shown to the user
    data: bytes
    identity: Identity | None = None  # None for a stream


def expand(paths: list[str], on_error: Callable[[str], None] | None = None) -> list[str]:
    """Files as given, and every regular `*.dcml` file below each directory, sorted; `-` is
    standard input. A folder that cannot be listed is passed to `on_error` as `path: reason` and
    the search goes on (without `on_error` it is a UsageError)."""
    found: list[str] = []
    for p in paths:
        if p == STDIN:
            found.append(p)
        elif os.path.isdir(p):
            found.extend(_search(p, on_error or _raise))
        elif os.path.exists(p):
            found.append(p)
        else:
            raise UsageError(f"{p}: no such file or directory")
    return found


def _raise(message: str) -> None:
    raise UsageError(message)


def _search(folder: str, on_error: Callable[[str], None]) -> list[str]:
    def unreadable(e: OSError) -> None:
        on_error(f"{e.filename or folder}: cannot read folder: {e.strerror or e}")

    found: list[Path] = []
    # Symbolic links to folders are not followed (no loops); links to files are.
    for root, _dirs, names in os.walk(folder, onerror=unreadable):
        found.extend(Path(root, n) for n in names if n.endswith(".dcml"))
    return [str(f) for f in sorted(found) if f.is_file()]  # `./a.dcml` shown as `a.dcml`


def read(path: str, regular_only: bool = False) -> Source:
    """The bytes of a file, or of standard input for `-`. With `regular_only`, anything but a
    regular file (a pipe, a device) is refused without being opened."""
    if path == STDIN:
        return Source("<stdin>", _read_stdin())
    try:
        if regular_only and not stat.S_ISREG(os.stat(path).st_mode):
            raise UsageError(f"{path}: {_not_regular(os.stat(path).st_mode)}")
        # O_NONBLOCK: opening a named pipe with no writer returns at once instead of waiting.
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise UsageError(f"{path}: cannot read: {e.strerror or e}") from None
    try:
        st = os.fstat(fd)
    except OSError as e:
        os.close(fd)
        raise UsageError(f"{path}: cannot read: {e.strerror or e}") from None
    if stat.S_ISDIR(st.st_mode):  # before open(), which refuses a folder with IsADirectoryError
        os.close(fd)
        raise UsageError(f"{path}: is a folder; give a .dcml file")
    with open(fd, "rb", closefd=True) as f:
        try:
            if not stat.S_ISREG(st.st_mode) and regular_only:  # replaced since the stat above
                raise UsageError(f"{path}: {_not_regular(st.st_mode)}")
            os.set_blocking(fd, True)  # a pipe with a writer is read to its end, as a file is
            if stat.S_ISREG(st.st_mode):
                return Source(path, f.read(), Identity.of(st))
            data = _capped(f.read(MAX_STREAM_BYTES + 1), path)
        except OSError as e:
            raise UsageError(f"{path}: cannot read: {e.strerror or e}") from None
    if not data and stat.S_ISFIFO(st.st_mode):
        raise UsageError(f"{path}: a named pipe with nothing written to it (no program is writing to it)")
    return Source(path, data)


def _read_stdin() -> bytes:
    stream = sys.stdin
    if stream is None:
        raise UsageError("standard input is closed; give a file name instead of -")
    try:
        return _capped(stream.buffer.read(MAX_STREAM_BYTES + 1), "standard input")
    except OSError as e:
        raise UsageError(f"cannot read standard input: {e.strerror or e}") from None


def _capped(data: bytes, what: str) -> bytes:
    if len(data) > MAX_STREAM_BYTES:
        raise UsageError(f"{what}: more than {MAX_STREAM_BYTES // (1024 * 1024)} MiB; not a DCML model")
    return data


def _not_regular(mode: int) -> str:
    kind = (
        "a named pipe"
        if stat.S_ISFIFO(mode)
        else "a device"
        if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
        else "a socket"
        if stat.S_ISSOCK(mode)
        else "a folder"
        if stat.S_ISDIR(mode)
        else "not a regular file"
    )
    return f"is {kind}; only regular files are rewritten (pipe it through `dcml fmt -` instead)"


def cannot_write(error: OSError, what: str = "the output") -> str:
    """`cannot write PATH: why` for an output that could not be written, saying what a named pipe's
    ENXIO (nobody reads it) or a non-folder's EEXIST means rather than only the system's words."""
    path = error.filename or what
    why = error.strerror or str(error)
    try:
        mode = os.stat(path).st_mode if error.filename else 0
    except OSError:
        mode = 0
    if stat.S_ISFIFO(mode) and error.errno == errno.ENXIO:
        why += " (a named pipe nobody is reading)"
    elif mode and not stat.S_ISDIR(mode) and error.errno in (errno.EEXIST, errno.ENOTDIR):
        why += f" ({kind(mode, 'a file')}, not a folder)"
    return f"cannot write {path}: {why}"
