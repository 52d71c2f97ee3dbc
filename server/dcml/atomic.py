"""Replacing a file's contents all at once, for the commands that write files (`dcml generate`,
`dcml fmt`, every output through `dcml.outputs`), and moving a built library into place; the
other modules that write files are listed in docs/architecture.md ("Who writes files").

The new bytes go to a temporary file in the same folder (`os.replace` cannot cross file systems),
which is then renamed over the old file: a reader, or a crash, never sees half a file, and a
failure at any step leaves the old file as it was and no temporary file behind.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable


class OwnerNotKept(Exception):
    """The new file could not be given the owner and group asked for (only root may give a file away)."""


class AttributesNotKept(Exception):
    """The new file could not be given the extended attributes asked for (the message names them)."""


def attributes(path: str | os.PathLike[str]) -> dict[str, bytes]:
    """The extended attributes of the file at `path` (POSIX ACLs and security labels among them on
    Linux), {} where the system or the file system has none."""
    if not hasattr(os, "listxattr"):
        return {}
    try:
        names = os.listxattr(path)
    except OSError:  # not supported here
        return {}
    found = {}
    for name in names:
        with contextlib.suppress(OSError):  # gone meanwhile
            found[name] = os.getxattr(path, name)
    return found


def replace(
    path: str | os.PathLike[str],
    data: bytes,
    mode: int,
    owner: tuple[int, int] | None = None,
    durable: bool = False,
    before_replace: Callable[[], None] | None = None,
    xattrs: dict[str, bytes] | None = None,
) -> None:
    """Make `path` hold `data`, with permissions `mode` and, if given, `owner` (uid, gid) and
    extended attributes `xattrs` (AttributesNotKept when one cannot be set: nothing is replaced).

    `durable`: the bytes reach the disk before the rename (so a crash cannot leave an empty file
    in place of a full one). `before_replace` runs last, just before the rename: an exception it
    raises refuses the replacement. A symbolic link at `path` is replaced, not followed: resolve
    it first to write through it."""
    folder, name = os.path.split(os.fspath(path))
    fd, temporary = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=folder or ".")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            if durable:
                f.flush()
                os.fsync(f.fileno())
            if owner is not None:
                made = os.fstat(f.fileno())
                if (made.st_uid, made.st_gid) != owner:
                    try:
                        os.fchown(f.fileno(), *owner)
                    except PermissionError:
                        raise OwnerNotKept(f"{owner[0]}:{owner[1]}") from None
            os.fchmod(f.fileno(), mode)  # after fchown, which clears the set-user-ID bits
            _set_attributes(f.fileno(), xattrs or {})  # after fchmod: an ACL sets the group bits itself
        if before_replace is not None:
            before_replace()
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def move_into_place(built: str | os.PathLike[str], path: str | os.PathLike[str], mode: int) -> None:
    """Give `built` (a file just made in the same folder or file system, e.g. a compiler's output) the
    permissions `mode` and rename it over `path` in one step: a reader sees the old file or the new
    one, never half of one."""
    os.chmod(built, mode)
    os.replace(built, path)


def _set_attributes(fd: int, xattrs: dict[str, bytes]) -> None:
    refused = []
    for name, value in xattrs.items():
        try:
            os.setxattr(fd, name, value)
        except OSError:
            refused.append(name)
    if refused:
        raise AttributesNotKept(", ".join(refused))
