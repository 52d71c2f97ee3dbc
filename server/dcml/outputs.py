"""Writing one output file (a CSV, a plot, a report): never through a symbolic link, never onto a
file that has other hard links, the new bytes renamed into place all at once (`atomic.replace`).

A symbolic link at an output's name (a cloned repository may hold `gen/M.simulation.csv ->
~/.bashrc`) is refused with a message naming it, as is a regular file with more than one hard link
(its other names would keep the old bytes or, written in place, get the new ones). The language
server's commands (`strict`) write regular files only. On the command line (and in the Python
API), where the user names the file, a device or a named pipe (`-o /dev/null`) is written into,
never replaced: renaming over it replaced /dev/null itself with a regular file for a user allowed
to write in /dev; so is what a system name under /dev or /proc leads to (`--plot /dev/stdout`, to
a terminal, a pipe or the file the shell opened). Any other link is refused there too, rather than
followed or replaced: remove it or name another file.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from .atomic import replace


class OutputRefused(OSError):
    """The output must not be written where it was asked (the message names the file and says why)."""

    def __init__(self, path: str | os.PathLike[str], why: str) -> None:
        super().__init__(errno.EPERM, why, os.fspath(path))
        self.why = why

    def __str__(self) -> str:
        return f"{self.filename}: {self.why}"


def kind(mode: int, otherwise: str = "not a regular file") -> str:
    """What a file of `mode` is, in words ("a named pipe", "a device", "a socket"), else `otherwise`."""
    if stat.S_ISFIFO(mode):
        return "a named pipe"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return otherwise


def _stream(mode: int) -> bool:
    return stat.S_ISFIFO(mode) or stat.S_ISCHR(mode) or stat.S_ISBLK(mode) or stat.S_ISSOCK(mode)


def _system_name(path: str | os.PathLike[str]) -> bool:
    """A name the system keeps for a descriptor (`/dev/stdout`, `/dev/fd/3`, `/proc/self/fd/1`): not
    a link a repository could hold."""
    absolute = os.path.abspath(path)
    return absolute.startswith(("/dev/", "/proc/"))


def check(path: str | os.PathLike[str], strict: bool = False) -> tuple[os.stat_result | None, bool]:
    """Whether `path` may be written, before anything is computed: OutputRefused (or
    IsADirectoryError) if not. Returns (what is there, None when nothing; whether it is written
    into rather than replaced: a device, a pipe, or a file behind `/dev/stdout`)."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None, False
    if stat.S_ISLNK(st.st_mode):
        try:
            through = os.stat(path)
        except OSError:
            through = None
        usable = through is not None and not stat.S_ISDIR(through.st_mode)
        if usable and not strict and (_stream(through.st_mode) or _system_name(path)):
            return through, True  # /dev/stdout to a terminal, a pipe or the file the shell opened
        raise OutputRefused(
            path,
            f"is a symbolic link (to {os.readlink(path)}); outputs are never written through a link: "
            "remove it or choose another output",
        )
    if stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(errno.EISDIR, "it is a folder", os.fspath(path))
    if stat.S_ISREG(st.st_mode):
        if st.st_nlink > 1:
            raise OutputRefused(
                path,
                f"has {st.st_nlink} hard links; an output is not written onto a file that has other names: "
                "remove this one or choose another output",
            )
        return st, False
    if strict:
        raise OutputRefused(path, f"is {kind(st.st_mode)}; the editor's commands write regular files only")
    return st, True


def write(path: str | os.PathLike[str], data: bytes, strict: bool = False) -> Path:
    """Make `path` hold `data` (see the module's docstring): a new file gets the usual permissions
    (0666 less the umask), an existing one keeps its own; OutputRefused when it must not be written."""
    st, into = check(path, strict)
    if into:
        _write_into(path, data)
    else:  # the rename replaces whatever took the name meanwhile (a link too), never a link's target
        replace(path, data, st.st_mode & 0o7777 if st is not None else 0o666 & ~_umask())
    return Path(path)


def _write_into(path: str | os.PathLike[str], data: bytes) -> None:
    """Write `data` into a device, a named pipe, or the file behind a system name such as
    `/dev/stdout` (appended: after what the shell's `>` left, i.e. nothing, or its `>>`); OSError
    naming `path` (a pipe nobody reads is ENXIO at once, not a wait; /dev/full is ENOSPC). What was
    opened is checked again: a regular file that took another name meanwhile is not written into."""
    flags = os.O_WRONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags | (os.O_APPEND if _system_name(path) else 0))
        try:
            if not _stream(os.fstat(fd).st_mode) and not _system_name(path):
                raise OutputRefused(path, "was replaced by a regular file while it was written; not written")
            os.set_blocking(fd, True)
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]
        finally:
            os.close(fd)
    except OutputRefused:
        raise
    except OSError as error:
        raise OSError(error.errno, error.strerror, os.fspath(path)) from None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
