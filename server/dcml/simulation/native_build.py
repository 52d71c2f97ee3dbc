"""Building native libraries and keeping them: the C compiler (`$CC`, split like a shell command
line, or `cc` on PATH, with FLAGS), a probe that says whether it works, and the user's private
cache of libraries named by the hash of their sources (`source_key`).

Libraries are cached under the user's cache folder (`$XDG_CACHE_HOME/dcml/native`, else
`~/.cache/dcml/native`, created 0700), so a source is compiled once. A shared library runs code
when loaded, so one is loaded only when the folder and the file are owned by the current user and
writable by nobody else, and neither is a symbolic link (the folder checked with `os.lstat`, the
file on its open descriptor), and every folder above (from /) belongs to the user or root and is
writable by nobody else unless sticky; otherwise the library is built in a private temporary folder
for this process. A build goes to a temporary file renamed into place, so no reader sees half a
library. The folder keeps the KEEP_LIBRARIES most recently used libraries, and loses the `.build-*`
folders a killed build left (`prune`, after each build). `dcml.simulation.native` builds a model's
library here; the planner's checker is a `standalone` one.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import platform
import shlex
import shutil
import stat
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .. import atomic
from ..language.tablecache import cache_root, open_private, private_folder, trusted_path

FLAGS = ("-O2", "-shared", "-fPIC", "-ffp-contract=off")  # IEEE arithmetic: no fused or reordered operations


#: Seconds a compilation may take before it is given up.
BUILD_TIMEOUT = 300
#: Seconds after which a `.build-*` folder in the cache is a killed build's leftover (no build takes as long).
STALE_BUILD = 2 * BUILD_TIMEOUT


class BuildError(Exception):
    """The native library could not be built; the message says why."""


_FOUND: dict[tuple[str, str], list[str] | None] = {}


def compiler() -> list[str] | None:
    """The C compiler's command line: `$CC` or `cc`, when it can be found (looked up once per
    value of CC and PATH)."""
    key = (os.environ.get("CC", ""), os.environ.get("PATH", ""))
    if key not in _FOUND:
        command = shlex.split(key[0] or "cc")
        _FOUND[key] = command if command and shutil.which(command[0]) is not None else None
    return _FOUND[key]


_PROBES: dict[tuple[str, ...], str | None] = {}


def unavailable(command: list[str] | None = None) -> str | None:
    """None when a C compiler works here (`command`, default `compiler()`), else why not (one line).
    A tiny probe is compiled once per process and compiler."""
    command = command or compiler()
    if command is None:
        wanted = os.environ.get("CC") or "cc"
        return f"no C compiler: `{wanted}` is not on PATH (set CC to a C compiler)"
    key = tuple(command)
    if key not in _PROBES:
        with tempfile.TemporaryDirectory(prefix="dcml-probe-") as folder:
            src = Path(folder) / "probe.c"
            src.write_text("int dcml_probe(void) { return 42; }\n", encoding="utf-8")
            try:
                _compile(command, [src], Path(folder) / "probe.so", Path(folder))
                _PROBES[key] = None
            except BuildError as error:
                _PROBES[key] = str(error)
    return _PROBES[key]


def _compile(
    command: list[str], sources: list[Path], output: Path, cwd: Path, libs: tuple[str, ...] = ("-lm",)
) -> None:
    argv = [*command, *FLAGS, "-o", str(output), *map(str, sources), *libs]
    try:
        done = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=BUILD_TIMEOUT, check=False)
    except (OSError, subprocess.TimeoutExpired) as error:
        raise BuildError(f"`{command[0]}` could not run: {error}") from None
    if done.returncode != 0:
        first = next((line for line in done.stderr.splitlines() if "error" in line), done.stderr.strip()[:200])
        raise BuildError(f"`{shlex.join(command)}` failed: {first}")


@dataclass(frozen=True, eq=False)
class Library:
    """A loaded native library for one model and one set of action expressions."""

    handle: ctypes.CDLL
    path: str
    n: int
    m: int
    key: str  # the hash of its sources


#: Libraries loaded by this process, by the hash of their sources (models with the same code share one).
_LOADED: dict[str, Library] = {}
_LOAD_LOCK = threading.Lock()


def find(key: str) -> Library | None:
    """This process's library named `key`, if it has loaded one (a dict read: no lock on the warm path)."""
    return _LOADED.get(key)


def keep(library: Library) -> Library:
    """Keep `library` as this process's for its key, unless another thread kept one first (that one)."""
    with _LOAD_LOCK:
        return _LOADED.setdefault(library.key, library)


def standalone(sources: dict[str, str], command: list[str] | None = None) -> Library:
    """A library of C `sources` that needs no model (the planner's validity checker): built, cached and
    loaded as a model's is, named by the hash of its sources; its functions are the caller's to
    declare. BuildError if it cannot be built."""
    command = command or compiler()
    if command is None:
        raise BuildError(unavailable() or "no C compiler")
    key = source_key(command, sources)
    with _STANDALONE_LOCK:  # two threads asking for one library wait for one build
        found = find(key)
        if found is None:
            found = keep(load(command, sources, key, 0, 0))
    return found


_STANDALONE_LOCK = threading.Lock()


def source_key(command: list[str], sources: dict[str, str]) -> str:
    """The hash naming a library: every source file's name and full text, the compiler and its flags,
    the machine (so a changed source or compiler builds a new library)."""
    digest = hashlib.sha256()
    for part in (shlex.join(command), " ".join(FLAGS), platform.machine(), *sorted(sources), *sources.values()):
        digest.update(part.encode("utf-8") + b"\0")
    return digest.hexdigest()[:32]


def load(
    command: list[str],
    sources: dict[str, str],
    key: str,
    n: int,
    m: int,
    declare: Callable[[ctypes.CDLL], None] | None = None,
    libs: tuple[str, ...] = ("-lm",),
) -> Library:
    """The library of `sources` named `key`: loaded from the private cache folder, or built there
    (or, without one, for this process only); `declare` gives its functions their C types; `libs`:
    what it links (after the sources: C++ ones take a C++ compiler as `command`)."""
    folder = _private_folder()
    if folder is not None:
        target = folder / f"dcml-{key}.so"
        handle = _load_private(target)
        if handle is None:
            _build(command, sources, target, folder, libs)
            handle = _load_private(target)
            prune(folder, keep=target)
        else:
            with contextlib.suppress(OSError):  # used now: the last to go when the cache is pruned
                os.utime(target)
        if handle is None:
            raise BuildError(f"the library built into {folder} could not be loaded")
        path = str(target)
    else:  # no private cache folder: build for this process only, and leave nothing behind
        scratch = Path(tempfile.mkdtemp(prefix="dcml-native-"))
        if not trusted_path(scratch.parent):  # another user could swap the folder before the load
            shutil.rmtree(scratch, ignore_errors=True)
            raise BuildError(
                f"neither the cache folder nor the temporary folder {scratch.parent} is safe from other users "
                "(set XDG_CACHE_HOME or TMPDIR to a folder only you can write)"
            )
        try:
            _build(command, sources, scratch / "dcml.so", scratch, libs)
            handle = _load_private(scratch / "dcml.so")
        finally:  # a loaded library stays mapped without its file
            shutil.rmtree(scratch, ignore_errors=True)
        if handle is None:
            raise BuildError("the library could not be loaded")
        path = "(built for this process: no private cache folder)"
    if declare is not None:
        declare(handle)
    return Library(handle, path, n, m, key)


def load_cached(key: str, n: int, m: int, declare: Callable[[ctypes.CDLL], None] | None = None) -> Library | None:
    """The library named `key` from the private cache folder when it is there and safe to load (the
    checks of `load`), without its sources; None otherwise (the caller generates them and `load`s)."""
    folder = _private_folder()
    if folder is None:
        return None
    target = folder / f"dcml-{key}.so"
    handle = _load_private(target)
    if handle is None:
        return None
    with contextlib.suppress(OSError):  # used now: the last to go when the cache is pruned
        os.utime(target)
    if declare is not None:
        declare(handle)
    return Library(handle, str(target), n, m, key)


#: How many libraries the cache folder keeps (about 30 kB each): the most recently used ones.
KEEP_LIBRARIES = 256


def prune(folder: Path, keep: Path | None = None, limit: int | None = None) -> list[Path]:
    """Remove the least recently used libraries (`dcml-*.so`, by modification time: a load from
    the cache touches its file) beyond `limit` (default KEEP_LIBRARIES), never `keep`, and the
    `.build-*` folders that killed builds left (older than STALE_BUILD seconds: a build under way is
    younger); the paths removed. A library another process has loaded stays mapped there; one it is
    about to load is found missing and built again. Only this user's regular files and real folders
    are touched."""
    limit = KEEP_LIBRARIES if limit is None else limit
    removed = _leftover_builds(folder)
    found = []
    for path in folder.glob("dcml-*.so"):
        try:
            st = path.lstat()
        except OSError:
            continue
        if stat.S_ISREG(st.st_mode) and st.st_uid == os.getuid() and path != keep:
            found.append((st.st_mtime_ns, path))
    found.sort(reverse=True)
    for _, path in found[max(0, limit - (keep is not None)) :]:
        with contextlib.suppress(OSError):
            path.unlink()
            removed.append(path)
    return removed


def _leftover_builds(folder: Path) -> list[Path]:
    """Remove this user's `.build-*` folders older than STALE_BUILD seconds (a build killed before
    its cleanup left them); the folders removed."""
    removed = []
    now = time.time()
    for path in folder.glob(".build-*"):
        try:
            st = path.lstat()
        except OSError:
            continue
        if stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid() and now - st.st_mtime > STALE_BUILD:
            shutil.rmtree(path, ignore_errors=True)  # does not follow links inside (fd-based on Linux)
            if not os.path.lexists(path):
                removed.append(path)
    return removed


def cache_folder() -> Path | None:
    root = cache_root()
    return None if root is None else root / "native"


def _private_folder() -> Path | None:
    """The cache folder, created 0700 (with its parent) if missing, when it and its parent are real
    folders the current user controls; None otherwise."""
    folder = cache_folder()
    if folder is None or private_folder(folder.parent) is None:
        return None
    return private_folder(folder)


def _load_private(path: Path) -> ctypes.CDLL | None:
    """Load the library at `path` when it is a regular file (not a link) the current user controls.
    It is loaded by its path: it sits in a folder only the current user can write (checked before),
    so nobody else can put another file there between the check and the load. (Loading
    /proc/self/fd/N instead would be refused by the dynamic loader's name cache: a second library
    opened through a reused descriptor number would be taken for the first.)"""
    fd = open_private(path)
    if fd is None:
        return None
    os.close(fd)
    try:
        return ctypes.CDLL(str(path))
    except OSError:
        return None


def _build(
    command: list[str], sources: dict[str, str], target: Path, folder: Path, libs: tuple[str, ...] = ("-lm",)
) -> None:
    """Compile `sources` (the `.c` and `.cpp` files among them) into `target`: in a private temporary
    folder, then renamed into place."""
    work = Path(tempfile.mkdtemp(prefix=".build-", dir=folder))
    try:
        paths = []
        for name, text in sources.items():
            (work / name).write_text(text, encoding="utf-8")
            if name.endswith((".c", ".cpp")):
                paths.append(work / name)
        built = work / "out.so"
        _compile(command, paths, built, work, libs)
        atomic.move_into_place(built, target, 0o700)
    finally:
        shutil.rmtree(work, ignore_errors=True)
