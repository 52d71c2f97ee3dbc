"""The workspace folders' .dcml files: open documents as the editor has them, the others from disk
(analysed once per modification), read on a worker thread.

A workspace may hold anything: only regular files are read (a FIFO or a device would block the
read or never end), a link is followed only to a file inside a workspace folder, linked folders
are not entered, and a file over `MAX_FILE_BYTES` is skipped with a log line."""

from __future__ import annotations

import logging
import os
import stat
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path

from pygls.uris import from_fs_path, to_fs_path

from ..language import Analyzer, Document, decode
from .documents import Snapshot
from .positions import LineMap
from .server import Cancelled, DcmlServer, never

log = logging.getLogger("dcml.lsp")

MAX_FILE_BYTES = 8 * 1024 * 1024
_SKIP = frozenset({"node_modules", "__pycache__", ".git", ".hg", ".venv", "venv", "build", "dist"})
_OPEN_FLAGS = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NOCTTY", 0)
_OPEN_FLAGS |= getattr(os, "O_CLOEXEC", 0)

_Key = tuple[int, int, str]  # (mtime in ns, size, position encoding)
_Entry = tuple[_Key, Document | None, LineMap | None]  # (None, None): skipped
#: Resolved path → entry; only files seen by the last complete walk are kept.
_cache: dict[str, _Entry] = {}
_walking = threading.Lock()  # one walk at a time: they share the cache


def folders(ls: DcmlServer) -> list[Path]:
    """The workspace folders (or the root), as resolved local paths."""
    uris = [f.uri for f in ls.workspace.folders.values()]
    if not uris and ls.workspace.root_uri:
        uris = [ls.workspace.root_uri]
    paths = []
    for uri in uris:
        path = to_fs_path(uri)
        if path and os.path.isdir(path):
            paths.append(Path(path).resolve())
    return paths


def files(roots: list[Path], limit: int) -> Iterator[Path]:
    """Every *.dcml under the roots (not inside linked or hidden folders), up to `limit`."""
    count = 0
    for root in roots:
        for dirpath, dirnames, filenames in os.walk(root):  # does not follow linked folders
            dirnames[:] = sorted(d for d in dirnames if d not in _SKIP and not d.startswith("."))
            for name in sorted(filenames):
                if name.endswith(".dcml"):
                    count += 1
                    if count > limit:
                        return
                    yield Path(dirpath) / name


def inside(path: Path, roots: list[Path]) -> Path | None:
    """The file that `path` names, resolved, if it lies inside one of the roots."""
    try:
        real = path.resolve(strict=True)
    except (OSError, RuntimeError):  # a dangling link, a loop, a pseudo-file such as pipe:[…]
        return None
    return real if any(real.is_relative_to(root) for root in roots) else None


def read_regular(path: Path, limit: int = MAX_FILE_BYTES) -> tuple[os.stat_result, bytes] | None:
    """The bytes of `path` if it is a regular file of at most `limit` bytes, else None (logged).
    Opened without blocking and without following a link, then checked on the open descriptor, so
    a FIFO or device is never read even if it replaced the file since it was listed."""
    try:
        fd = os.open(path, _OPEN_FLAGS)
    except OSError as e:
        log.info("workspace: skipped %s: %s", path, e.strerror or e)
        return None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            log.info("workspace: skipped %s: not a regular file", path)
            return None
        if info.st_size > limit:
            log.warning("workspace: skipped %s: %d bytes, over the %d-byte limit", path, info.st_size, limit)
            return None
        os.set_blocking(fd, True)
        chunks, size = [], 0
        while size <= limit and (chunk := os.read(fd, min(1 << 20, limit + 1 - size))):
            chunks.append(chunk)
            size += len(chunk)
        if size > limit:  # grew since fstat
            log.warning("workspace: skipped %s: over the %d-byte limit", path, limit)
            return None
        return info, b"".join(chunks)
    except OSError as e:
        log.info("workspace: skipped %s: %s", path, e.strerror or e)
        return None
    finally:
        os.close(fd)


def _checked(real: Path, encoding: str, fresh: dict[str, _Entry]) -> _Entry | None:
    """The file's cached analysis, or a new one if it changed; None for a file that is skipped
    (a skipped regular file is remembered as such, so its log line comes once per change)."""
    name = str(real)
    try:
        info = os.stat(real, follow_symlinks=False)
    except OSError:
        return None
    key = (info.st_mtime_ns, info.st_size, encoding)
    cached = _cache.get(name)
    if cached is None or not stat.S_ISREG(info.st_mode) or cached[0] != key:
        got = read_regular(real)
        if got is None:
            cached = (key, None, None) if stat.S_ISREG(info.st_mode) else None
        else:
            info, data = got
            text, _ = decode(data)
            cached = ((info.st_mtime_ns, info.st_size, encoding), Analyzer().analyze(text), LineMap(text, encoding))
    if cached is not None:
        fresh[name] = cached
    return cached if cached is not None and cached[1] is not None else None


def documents(
    snapshots: Iterable[Snapshot], roots: list[Path], limit: int, encoding: str, cancelled=never
) -> list[tuple[str, Document, LineMap]]:
    """(uri, checked document, line map) of every open document (as snapshot on the event loop)
    and every other .dcml file of the workspace folders. Runs on a worker thread."""
    found = [(s.uri, s.analysis(), s.lines) for s in snapshots]
    seen = {uri for uri, _, _ in found}
    with _walking:
        fresh: dict[str, _Entry] = {}
        complete = False
        try:
            for path in files(roots, limit):
                if cancelled():
                    raise Cancelled
                uri = from_fs_path(str(path)) or path.as_uri()
                if uri in seen:
                    continue
                real = inside(path, roots)
                if real is None:
                    log.info("workspace: skipped %s: it leads outside the workspace folders", path)
                    continue
                entry = _checked(real, encoding, fresh)
                if entry is not None and entry[1] is not None and entry[2] is not None:
                    found.append((uri, entry[1], entry[2]))
            complete = True
        finally:
            if complete:  # forget files that are gone; a walk cut short keeps what it did not reach
                _cache.clear()
            _cache.update(fresh)
    return found
