"""A per-user cache of lark's analysed grammar (the LALR table), safe against other local users.

Building the table takes about as long as the rest of a `dcml-check` run, so it is cached. The
cache is a pickle, and unpickling runs code: a file is read only when nobody but the current user
could have written it. The folder (``$XDG_CACHE_HOME/dcml``, else ``~/.cache/dcml``, created 0700)
and the file must both be owned by the current user, writable by nobody else, and neither may be a
symbolic link; the folder is checked with `os.lstat`, the file on its open descriptor; every folder
above it must be the user's or root's and writable by nobody else unless sticky (`trusted_path`). Otherwise the
parser is built without the cache. Writes go to a temporary file in the folder, renamed into place,
so that a reader never sees half a file. Any failure just means building the parser.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import pickle
import stat
import sys
import tempfile
from pathlib import Path
from typing import Any

import lark

#: Options lark restores from the pickle; those that hold live objects are given again on load.
_GIVEN_ON_LOAD = ("transformer",)


def cache_root() -> Path | None:
    """The per-user cache folder, or None when the platform has no user ids to check against."""
    if not hasattr(os, "getuid"):
        return None
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if os.path.isabs(xdg) else Path.home() / ".cache"
    return base / "dcml"


def cache_path(grammar: str | None = None, options: dict[str, Any] | None = None) -> Path | None:
    """The cache file for this grammar, these options, this lark and this Python; by default the
    core parser's (`grammar.lark_parser`)."""
    if grammar is None or options is None:
        from .grammar import core_options, grammar_text

        grammar, options = grammar_text(), core_options()
    root = cache_root()
    if root is None:
        return None
    described = repr(sorted((k, _describe(v)) for k, v in options.items() if k not in _GIVEN_ON_LOAD))
    key = f"{grammar}\0{described}\0{lark.__version__}\0{sys.version_info[:2]}"
    return root / f"lark-{hashlib.sha256(key.encode()).hexdigest()[:24]}.pickle"


def cached_lark(grammar: str, **options: Any) -> lark.Lark:
    """`lark.Lark(grammar, parser="lalr", **options)`, its table taken from the cache when safe."""
    path = cache_path(grammar, options)
    folder = private_folder(path.parent) if path is not None else None
    if folder is not None:
        data = _read_private(path)
        if data is not None:
            try:
                return _load(data, options)
            except Exception:  # a stale or corrupt cache: rebuild it
                pass
    parser = lark.Lark(grammar, **options)
    if folder is not None:
        _write_atomically(parser, path)
    return parser


def _describe(value: Any) -> str:
    return f"{value.__module__}.{value.__qualname__}" if isinstance(value, type) else repr(value)


def is_private(st: os.stat_result) -> bool:
    """Owned by the current user and writable by nobody else."""
    return st.st_uid == os.getuid() and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)


def is_trusted_folder(st: os.stat_result) -> bool:
    """A folder no other user can change: owned by the current user or by root, and writable by its
    group or by others only with the sticky bit (as /tmp: nobody may rename another's entries)."""
    if not stat.S_ISDIR(st.st_mode) or st.st_uid not in (os.getuid(), 0):
        return False
    return not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH) or bool(st.st_mode & stat.S_ISVTX)


#: Symbolic links followed in one path before it is given up (the system's own limit is 40).
_MAX_LINKS = 40


def trusted_path(folder: str | os.PathLike[str]) -> bool:
    """Whether every folder from / down to `folder` (itself included) is trusted
    (`is_trusted_folder`), following symbolic links as the system does and checking each link's
    target path the same way: nobody else could rename or replace one of them. A part that does not
    exist yet is fine (this user creates it)."""
    links = [0]

    def walk(path: str) -> bool:
        current = os.sep
        if not is_trusted_folder(os.lstat(current)):
            return False
        for part in Path(path).parts[1:]:
            if part in (".", ""):
                continue
            if part == "..":
                current = os.path.dirname(current)  # `current` has no links in it: `..` is its parent
                continue
            step = os.path.join(current, part)
            try:
                st = os.lstat(step)
            except FileNotFoundError:
                return True
            if stat.S_ISLNK(st.st_mode):
                links[0] += 1
                target = os.readlink(step)
                if links[0] > _MAX_LINKS or not walk(os.path.join(current, target)):
                    return False
                current = os.path.realpath(step)
            elif is_trusted_folder(st):
                current = step
            else:
                return False
        return True

    try:
        return walk(os.path.abspath(folder))
    except OSError:
        return False


def private_folder(folder: Path) -> Path | None:
    """The folder, created 0700 if missing, when it is a real folder the current user controls and
    every folder above it is trusted (`trusted_path`: a group- or world-writable parent without the
    sticky bit would let another user swap it). (Also used by the native simulation engine's cache of
    compiled libraries.)"""
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
        with contextlib.suppress(FileExistsError):
            folder.mkdir(mode=0o700)
        st = os.lstat(folder)
    except OSError:
        return None
    if not (stat.S_ISDIR(st.st_mode) and is_private(st)) or not trusted_path(folder.parent):
        return None
    return folder


def open_private(path: Path) -> int | None:
    """A descriptor open for reading on `path` when it is a regular file (not a link) the current
    user controls, checked on the open descriptor itself; None otherwise. The caller closes it."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError:  # missing, or a symbolic link (O_NOFOLLOW)
        return None
    try:
        st = os.fstat(fd)
    except OSError:
        os.close(fd)
        return None
    if stat.S_ISREG(st.st_mode) and is_private(st):
        return fd
    os.close(fd)
    return None


def _read_private(path: Path) -> bytes | None:
    """The file's bytes when it is a regular file (not a link) the current user controls."""
    fd = open_private(path)
    if fd is None:
        return None
    with os.fdopen(fd, "rb") as f:
        return f.read()


def _load(data: bytes, options: dict[str, Any]) -> lark.Lark:
    # The same call lark's own `cache=` option makes: the table from the pickle, the live objects
    # (the transformer, whose methods become the parser's callbacks) given again.
    parser = lark.Lark.__new__(lark.Lark)
    return parser._load(pickle.loads(data), **{k: options[k] for k in _GIVEN_ON_LOAD if k in options})


def _write_atomically(parser: lark.Lark, path: Path) -> None:
    try:
        fd, temporary = tempfile.mkstemp(dir=path.parent, prefix=".lark-", suffix=".tmp")  # created 0600
    except OSError:
        return
    try:
        with os.fdopen(fd, "wb") as f:
            parser.save(f, exclude_options=_GIVEN_ON_LOAD)
        os.replace(temporary, path)
    except Exception:  # a cache that cannot be written only makes the next start slower
        with contextlib.suppress(OSError):
            os.unlink(temporary)
