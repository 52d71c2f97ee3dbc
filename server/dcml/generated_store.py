"""What a run needs of a model's generated code, kept on disk between processes, so that a process
simulating (or planning with) a model compiled before imports no SymPy: the generated Python class's
source (`dcml.numeric.compile`), the CasADi class's (the planner's trajectory optimization) and the
name of the native library built for the model and its actions (`dcml.simulation.native`), each a
small text entry named by the hash of what it is derived from — the model's name and text, the
options, and the generators themselves (every source file of the layers that produce it, by name,
size and modification time, as Python checks its own bytecode).

An entry is code or names code, so it is trusted as the native library cache trusts a library
(`dcml.simulation.native_build`): it sits in the user's private cache folder
(`$XDG_CACHE_HOME/dcml/generated`, else `~/.cache/dcml/generated`, created 0700, every folder above
it the user's or root's and writable by nobody else unless sticky), and is read only when it is a
regular file (opened without following a link) owned by the current user and writable by nobody
else, checked on the open descriptor. Anything else — missing, tampered, unreadable, stale — is a
miss: the caller generates again and the entry is written anew (to a temporary file renamed into
place, so no reader sees half an entry). The folder keeps the KEEP most recently used entries.
"""

from __future__ import annotations

import builtins
import contextlib
import functools
import hashlib
import os
import stat
import types
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from . import __version__, atomic
from .language.tablecache import cache_root, open_private, private_folder

if TYPE_CHECKING:
    from .language.model import Model

#: How many entries the folder keeps (the most recently used; a Python class is about 30 kB).
KEEP = 512
#: The layers whose source files make a generated class or a library's C (a change in one is a new key).
GENERATORS = ("language", "symbolic", "codegen", "numeric", "simulation", "planning")


@functools.cache
def fingerprint() -> str:
    """The generators' identity: dcml's version and every source file of GENERATORS by name, size
    and modification time (stat only: no file is read)."""
    package = Path(__file__).resolve().parent
    digest = hashlib.sha256(__version__.encode())
    for layer in GENERATORS:
        for folder, names, files in os.walk(package / layer):
            names[:] = sorted(n for n in names if n != "__pycache__")  # walked in order, bytecode left out
            for name in sorted(files):
                if name.endswith((".py", ".c", ".cpp", ".h", ".lark")):
                    with contextlib.suppress(OSError):
                        st = os.stat(os.path.join(folder, name))
                        digest.update(f"{folder}/{name}\0{st.st_size}\0{st.st_mtime_ns}\0".encode())
    return digest.hexdigest()


def generated_class(model: Model, target: str, namespace: str) -> type:
    """The class of the `target` backend's code for `model` (one model per module: its name does not
    depend on the model's siblings), loaded in memory as module `namespace.<model name>`: from its
    stored source when an earlier process generated it, else generated (GenerationError as
    `dcml.codegen.generate` raises it) and stored."""
    entry = key(f"{target}-class", (model.name, model.text)) if model.text else None  # textless: nothing to key by
    text = None if entry is None else read(entry)
    if text is not None:
        with contextlib.suppress(Exception):  # a damaged entry: generated again below
            return _load_class(model, namespace, "stored", text)
    from .codegen import generate
    from .language.document import Document

    (path, text), *_ = generate(Document("", (model,), ()), target).items()
    loaded = _load_class(model, namespace, path, text)
    if entry is not None:
        write(entry, text)
    return loaded


def _load_class(model: Model, namespace: str, path: str, text: str) -> type:
    module = types.ModuleType(f"{namespace}.{model.name}")
    exec(builtins.compile(text, f"<dcml generated {path}>", "exec"), module.__dict__)
    return getattr(module, module.__all__[0])


def key(kind: str, parts: Iterable[str]) -> str:
    """The name of the entry of `kind` derived from `parts` (with the generators' fingerprint)."""
    digest = hashlib.sha256(f"{kind}\0{fingerprint()}\0".encode())
    for part in parts:
        digest.update(part.encode("utf-8", "surrogatepass") + b"\0")
    return f"{kind}-{digest.hexdigest()[:40]}"


def folder() -> Path | None:
    """The private folder of entries, created 0700 when missing; None when there is none that is safe."""
    root = cache_root()
    if root is None or private_folder(root) is None:
        return None
    return private_folder(root / "generated")


def read(name: str) -> str | None:
    """The entry `name` (`key`), or None: missing, or not a regular file the current user controls
    (see the module docstring), or not text."""
    where = folder()
    if where is None:
        return None
    path = where / name
    fd = open_private(path)
    if fd is None:
        return None
    try:
        with os.fdopen(fd, "rb") as f:
            text = f.read().decode("utf-8")
            with contextlib.suppress(OSError):  # used now: the last to go when the folder is pruned
                os.utime(f.fileno())
    except (OSError, UnicodeDecodeError):
        return None
    return text


def write(name: str, text: str) -> None:
    """Keep `text` as the entry `name` (0600, replaced at once); a folder that is not safe or a
    failed write only means generating again next time."""
    where = folder()
    if where is None:
        return
    path = where / name
    with contextlib.suppress(OSError):  # (a link where the entry goes is replaced, not followed)
        atomic.replace(path, text.encode("utf-8"), 0o600)
        prune(where)


def prune(where: Path, limit: int = KEEP) -> list[Path]:
    """Remove this user's least recently used entries beyond `limit`; the paths removed."""
    found = []
    for path in where.iterdir():
        with contextlib.suppress(OSError):
            st = path.lstat()
            if stat.S_ISREG(st.st_mode) and st.st_uid == os.getuid() and not path.name.startswith("."):
                found.append((st.st_mtime_ns, path))
    removed = []
    if len(found) > limit:
        found.sort(reverse=True)
        for _, path in found[limit:]:
            with contextlib.suppress(OSError):
                path.unlink()
                removed.append(path)
    return removed
