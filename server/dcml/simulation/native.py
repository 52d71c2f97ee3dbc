"""The native engine: the model's generated C (the C backend's public generation) with the
integrators of `csrc`, compiled at run time by the system C compiler and loaded with ctypes.

Compiler: `$CC` (split like a shell command line) or `cc` on PATH, with `-O2 -shared -fPIC`.
Libraries are cached under the user's cache folder (`$XDG_CACHE_HOME/dcml/native`, else
`~/.cache/dcml/native`, created 0700), named by a hash of their sources and of the compiler
command, so a model is compiled once. A shared library runs code when loaded, so one is loaded only
when the folder and the file are owned by the current user and writable by nobody else, and neither
is a symbolic link (the folder checked with `os.lstat`, the file on its open descriptor);
otherwise the library is built in a private temporary folder for this process.
A build goes to a temporary file renamed into place, so no reader sees half a library.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import re
import shlex
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from .. import atomic
from ..language import facts
from ..language.document import Document
from ..language.model import Model
from ..language.tablecache import cache_root, open_private, private_folder
from .errors import SimulationError

FLAGS = ("-O2", "-shared", "-fPIC", "-ffp-contract=off")
_STATUS_NONFINITE, _STATUS_TOO_SMALL, _STATUS_NO_MEMORY = 1, 2, 3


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


def unavailable() -> str | None:
    """None when a C compiler works here, else why not (one line). A tiny probe is compiled once per
    process and compiler."""
    command = compiler()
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


def _compile(command: list[str], sources: list[Path], output: Path, cwd: Path) -> None:
    argv = [*command, *FLAGS, "-o", str(output), *map(str, sources), "-lm"]
    try:
        done = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=300, check=False)
    except (OSError, subprocess.TimeoutExpired) as error:
        raise BuildError(f"`{command[0]}` could not run: {error}") from None
    if done.returncode != 0:
        first = next((line for line in done.stderr.splitlines() if "error" in line), done.stderr.strip()[:200])
        raise BuildError(f"`{shlex.join(command)}` failed: {first}")


# -- the model's C and the library's sources --------------------------------------------------------


def _model_c(model: Model) -> tuple[str, str, str, str]:
    """(header name, header text, source name, source text) of the model's generated C: one of the
    model's stages, kept once per model text."""
    from ..codegen import generate

    files = generate(Document("", (model,), ()), "c")
    (h_name, h_text), *_ = [(p, t) for p, t in files.items() if p.endswith(".h")]
    (c_name, c_text), *_ = [(p, t) for p, t in files.items() if p.endswith(".c")]
    return h_name, h_text, c_name, c_text


MODEL_C = facts.register("native-c", _model_c)


@dataclass(frozen=True)
class Library:
    """A loaded native library for one model and one set of action expressions."""

    handle: ctypes.CDLL
    path: str
    n: int
    m: int


_LOADED: dict[str, Library] = {}
#: (model text, differential, actions' C, compiler) -> the key of `_LOADED`: skips hashing again.
_KEYS: dict[tuple, str] = {}


def library(model: Model, differential: tuple[int, ...], actions_c: str) -> Library:
    """The compiled library (from this process, the cache, or built now); BuildError if it cannot be."""
    from . import csrc

    command = compiler()
    if command is None:
        raise BuildError(unavailable() or "no C compiler")
    known = _KEYS.get((model.text, differential, actions_c, tuple(command)))
    if known is not None and known in _LOADED:
        return _LOADED[known]
    h_name, h_text, c_name, c_text = facts.get(model, MODEL_C)
    match = re.search(r"\bvoid (\w+)_rhs\(", h_text)
    if match is None:
        raise BuildError("the generated C header declares no rhs function")
    n, m = len(model.configs), len(model.actions)
    sim_text = csrc.source(h_name, match.group(1), n, m, differential, actions_c)
    sources = {h_name: h_text, c_name: c_text, "dcml_sim.c": sim_text}
    digest = hashlib.sha256()
    for part in (shlex.join(command), " ".join(FLAGS), platform.machine(), *sorted(sources), *sources.values()):
        digest.update(part.encode("utf-8") + b"\0")
    key = digest.hexdigest()[:32]
    if key in _LOADED:
        return _LOADED[key]
    folder = _private_folder()
    if folder is not None:
        handle = _load_private(folder / f"dcml-{key}.so")
        if handle is None:
            _build(command, sources, folder / f"dcml-{key}.so", folder)
            handle = _load_private(folder / f"dcml-{key}.so")
        if handle is None:
            raise BuildError(f"the library built into {folder} could not be loaded")
        path = str(folder / f"dcml-{key}.so")
    else:  # no private cache folder: build for this process only
        scratch = Path(tempfile.mkdtemp(prefix="dcml-native-"))
        _build(command, sources, scratch / "dcml.so", scratch)
        handle = _load_private(scratch / "dcml.so")
        if handle is None:
            raise BuildError("the library could not be loaded")
        path = str(scratch / "dcml.so")
    _declare(handle)
    lib = Library(handle, path, n, m)
    _LOADED[key] = lib
    _KEYS[(model.text, differential, actions_c, tuple(command))] = key
    return lib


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


def _build(command: list[str], sources: dict[str, str], target: Path, folder: Path) -> None:
    """Compile `sources` into `target`: in a private temporary folder, then renamed into place."""
    work = Path(tempfile.mkdtemp(prefix=".build-", dir=folder))
    try:
        paths = []
        for name, text in sources.items():
            (work / name).write_text(text, encoding="utf-8")
            if name.endswith(".c"):
                paths.append(work / name)
        built = work / "out.so"
        _compile(command, paths, built, work)
        atomic.move_into_place(built, target, 0o700)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _declare(handle: ctypes.CDLL) -> None:
    P = ctypes.POINTER
    d, i, long_ = ctypes.c_double, ctypes.c_int, ctypes.c_long
    handle.dcml_simulate.restype = i
    handle.dcml_simulate.argtypes = [
        P(d), P(d), i, P(d), P(d), P(i), P(d), i, d, d, d, i, P(d),
        P(P(d)), P(P(d)), P(long_), P(long_), P(d),
    ]  # fmt: skip
    handle.dcml_propagate.restype = None
    handle.dcml_propagate.argtypes = [P(d), long_, P(d), P(d), i, d, long_, i, i, P(d)]
    handle.dcml_free.restype = None
    handle.dcml_free.argtypes = [ctypes.c_void_p]


def _ptr(array, ctype=ctypes.c_double):
    return array.ctypes.data_as(ctypes.POINTER(ctype))


# -- simulate -----------------------------------------------------------------------------------------


def prepare(problem) -> Library:
    """The library for this problem's model and action expressions; BuildError if none can be had."""
    return library(problem.model, problem.differential, problem.actions.c_source())


def run(problem, lib: Library | None = None):
    """The whole simulation in one call of `dcml_simulate` (see `csrc`)."""
    import numpy as np

    from .diagnose import bad_value
    from .problem import RawRun

    if lib is None:
        try:
            lib = prepare(problem)
        except BuildError as error:
            raise SimulationError(f"the native engine is unavailable: {error}; use engine='scipy'") from None
    pieces = problem.actions.switches(0.0, problem.t_end)
    start = np.array([p[0] for p in pieces], dtype=float)
    end = np.array([p[1] for p in pieces], dtype=float)
    seg = np.array([p[2] for p in pieces], dtype=np.intc)
    useg = np.ascontiguousarray(problem.actions.constants(), dtype=float).reshape(-1)
    if useg.size == 0:
        useg = np.zeros(1)
    params = np.ascontiguousarray(problem.numeric.params, dtype=float)
    if params.size == 0:
        params = np.zeros(1)
    y0 = np.ascontiguousarray(problem.y0, dtype=float)
    req = np.zeros(1) if problem.times is None else np.ascontiguousarray(problem.times, dtype=float)
    nreq = 0 if problem.times is None else len(problem.times)
    t_out, y_out = ctypes.POINTER(ctypes.c_double)(), ctypes.POINTER(ctypes.c_double)()
    n_out = ctypes.c_long(0)
    stats = np.zeros(2, dtype=np.int_ if ctypes.sizeof(ctypes.c_long) == 8 else np.int32)
    fail = np.zeros(1 + lib.n + lib.m)
    status = lib.handle.dcml_simulate(
        _ptr(params), _ptr(y0), len(pieces), _ptr(start), _ptr(end), _ptr(seg, ctypes.c_int), _ptr(useg),
        1 if problem.method == "RK4" else 0, problem.rtol, problem.atol, problem.step or 0.0, nreq, _ptr(req),
        ctypes.byref(t_out), ctypes.byref(y_out), ctypes.byref(n_out), _ptr(stats, ctypes.c_long), _ptr(fail),
    )  # fmt: skip
    try:
        count = n_out.value
        t = np.ctypeslib.as_array(t_out, shape=(count,)).copy() if count else np.zeros(0)
        y = np.ctypeslib.as_array(y_out, shape=(count, lib.n)).copy() if count else np.zeros((0, lib.n))
    finally:
        lib.handle.dcml_free(ctypes.cast(t_out, ctypes.c_void_p))
        lib.handle.dcml_free(ctypes.cast(y_out, ctypes.c_void_p))
    if status == _STATUS_NO_MEMORY:
        raise SimulationError("native: out of memory for the outputs; ask for fewer (an output step)")
    if status in (_STATUS_NONFINITE, _STATUS_TOO_SMALL):
        state = fail[1 : 1 + lib.n]
        if status == _STATUS_NONFINITE:
            raise bad_value(problem, "native", float(fail[0]), state, "nonfinite", u=fail[1 + lib.n :])
        t_fail = float(t[-1]) if len(t) else 0.0
        raise bad_value(problem, "native", t_fail, y[-1] if len(y) else state, "required step size is too small")
    return RawRun(t, y, int(stats[0]), int(stats[1]))


# -- propagate ------------------------------------------------------------------------------------------


def propagate(numeric, X, U, dt: float, steps: int, method: str, per_step: bool, trajectory: bool):
    """`propagate` in one call of the batch kernel `dcml_propagate`."""
    import numpy as np

    from .problem import Problem  # noqa: F401  (documentation: same library as simulate's)

    model = numeric.model
    differential = tuple(i for i in range(numeric.n) if i not in set(numeric.algebraic))
    from .actions import Actions

    no_actions = Actions(model.name, tuple(a.name for a in model.actions), (), {}).c_source()
    try:
        lib = library(model, differential, no_actions)
    except BuildError as error:
        raise SimulationError(f"the native engine is unavailable: {error}; use engine='numpy'") from None
    N = X.shape[0]
    X = np.ascontiguousarray(X, dtype=float)
    U = np.ascontiguousarray(U, dtype=float)
    if U.size == 0:
        U = np.zeros(max(1, N * max(steps, 1)))
    params = np.ascontiguousarray(numeric.params, dtype=float)
    if params.size == 0:
        params = np.zeros(1)
    out = np.empty((N, steps + 1, numeric.n) if trajectory else (N, numeric.n))
    lib.handle.dcml_propagate(
        _ptr(params), N, _ptr(X), _ptr(U), int(per_step), dt, steps, 1 if method == "euler" else 0,
        int(trajectory), _ptr(out),
    )  # fmt: skip
    return out
