"""The native engine: the model's generated C (`dcml.codegen.c_library`: the code and the names of
its functions) with the C runtime `runtime/dcml_sim.c` (package data) and the two files `native_source`
writes for it, compiled at run time by the system C compiler and loaded with ctypes.

Building and caching the libraries is `native_build`'s (the compiler, the user's private cache).
"""

from __future__ import annotations

import ctypes
import itertools
import math
import os
import platform
import re
import threading
from dataclasses import dataclass

from .. import generated_store as stored
from ..language import facts
from ..language.model import Model
from . import cache, interrupt, limits, methods, native_build
from .diagnose import bad_value
from .inputs import MAX_OUTPUTS, MAX_STEPS, RawRun, SimulationInputs, check_start
from .native_build import BuildError, Library, compiler, unavailable
from .simulation_error import SimulationError

_STATUS_NONFINITE, _STATUS_TOO_SMALL, _STATUS_NO_MEMORY, _STATUS_SINGULAR = 1, 2, 3, 4
_STATUS_TOO_MANY, _STATUS_TOO_LONG, _STATUS_STOPPED, _STATUS_LIMIT = 5, 6, 7, 8


# -- the model's C and the library's sources --------------------------------------------------------


def _model_c(model: Model):
    """The model's generated C and the names of its functions (`codegen.c.CLibrary`): one of the
    model's stages, kept once per model text."""
    from ..codegen import c_library

    return c_library(model)


MODEL_C = facts.register("native-c", _model_c)


def library(model: Model, differential: tuple[int, ...], actions_c: str, command: list[str] | None = None) -> Library:
    """The compiled library (from this process, the cache, or built now) for the compiler `command`
    (default `compiler()`); BuildError if it cannot be. `actions_c`: the action expressions'
    `dcml_actions` and any C a caller adds (the planner's rules), placed in `dcml_model.h` after the
    model's sizes, kernel names and METHOD_* codes (see `native_source`). The model's simulation cache keeps the hash
    of its sources, so a warm call hashes nothing."""
    command = command or compiler()
    if command is None:
        raise BuildError(unavailable() or "no C compiler")
    models = cache.of(model)
    wanted = (differential, actions_c, tuple(command))
    found = native_build.find(models.libraries.get(wanted, ""))
    if found is not None:
        return found
    with models.build_lock:  # two threads asking for one library wait for one build
        # the library's name as an earlier process found it: loaded without generating its C (nor importing SymPy)
        parts = (model.name, model.text, repr(differential), actions_c, platform.machine(), *command)
        entry = stored.key("native-library", parts) if model.text else None  # a textless model: nothing to key by
        key = None if entry is None else stored.read(entry)
        if key is not None and _LIBRARY_KEY.fullmatch(key):
            found = native_build.find(key)
            if found is None:
                n, m = len(model.configs), len(model.actions)
                loaded = native_build.load_cached(key, n, m, declare=_declare)
                found = None if loaded is None else native_build.keep(loaded)
            if found is not None:
                models.libraries[wanted] = key
                return found
        from ..codegen import GenerationError

        try:
            key, sources, n, m = _sources(model, differential, actions_c, command)
        except GenerationError as error:
            raise BuildError(f"the model's C code cannot be generated: {error}") from None
        found = native_build.find(key)
        if found is None:  # built (or loaded from the disk cache) outside the process-wide lock
            found = native_build.keep(native_build.load(command, sources, key, n, m, declare=_declare))
        models.libraries[wanted] = key
        if entry is not None and not found.path.startswith("("):  # in the cache folder (not for this process only)
            stored.write(entry, key)
        return found


#: What a stored library name may be (`native_build.source_key`): anything else is refused.
_LIBRARY_KEY = re.compile(r"[0-9a-f]{32}")


def _sources(model: Model, differential: tuple[int, ...], actions_c: str, command: list[str]):
    """(the hash naming the library, its sources by file name, n, m): the hash covers every file's
    full text (the runtime's too, so a changed runtime builds a new library) and the compiler."""
    from . import native_source

    n, m = len(model.configs), len(model.actions)
    sources = native_source.sources(facts.get(model, MODEL_C), n, m, differential, actions_c)
    return native_build.source_key(command, sources), sources, n, m


def _declare(handle: ctypes.CDLL) -> None:
    P = ctypes.POINTER
    d, i, long_, void = ctypes.c_double, ctypes.c_int, ctypes.c_long, ctypes.c_void_p
    handle.dcml_simulate.restype = i
    handle.dcml_simulate.argtypes = [P(_Sim), i, void, void, void, long_, P(void), void, void]
    handle.dcml_project_rows.restype = None
    handle.dcml_project_rows.argtypes = [void, long_, void, void, long_]
    handle.dcml_step_rows.restype = None
    handle.dcml_step_rows.argtypes = [void, long_, void, void, long_, long_, d, long_, i, void, long_]
    handle.dcml_project_rows_p.restype = None
    handle.dcml_project_rows_p.argtypes = [void, long_, long_, void, void, long_]
    handle.dcml_step_rows_p.restype = None
    handle.dcml_step_rows_p.argtypes = [void, long_, long_, void, void, long_, long_, d, long_, i, void, long_]
    handle.dcml_propagate.restype = None
    handle.dcml_propagate.argtypes = [P(d), long_, P(d), P(d), i, d, long_, i, i, P(d)]
    handle.dcml_free.restype = None
    handle.dcml_free.argtypes = [void]


def _doubles(values) -> ctypes.Array:
    """A C array of the values (one element at least, so that it has an address)."""
    values = list(values) or [0.0]
    return (ctypes.c_double * len(values))(*values)


# -- simulate -----------------------------------------------------------------------------------------


def prepare(problem: SimulationInputs, command: list[str] | None = None) -> Library:
    """The library for this problem's model and action expressions; BuildError if none can be had."""
    return library(problem.model, problem.differential, problem.actions.c_source(), command)


class _Sim(ctypes.Structure):
    """`dcml_sim_t`: one simulation's inputs but its start (see `runtime/dcml_sim.c`)."""

    _fields_ = [
        ("p", ctypes.c_void_p),
        ("piece_start", ctypes.c_void_p),
        ("piece_end", ctypes.c_void_p),
        ("piece_seg", ctypes.c_void_p),
        ("useg", ctypes.c_void_p),
        ("until", ctypes.c_void_p),
        ("req", ctypes.c_void_p),
        ("rtol", ctypes.c_double),
        ("atol", ctypes.c_double),
        ("hfix", ctypes.c_double),
        ("npieces", ctypes.c_int),
        ("nseg", ctypes.c_int),
        ("method", ctypes.c_int),
        ("nreq", ctypes.c_int),
        ("watch_idx", ctypes.c_void_p),
        ("watch_lo", ctypes.c_void_p),
        ("watch_hi", ctypes.c_void_p),
        ("nwatch", ctypes.c_int),
        ("watch_project", ctypes.c_int),
        ("watch_stop", ctypes.c_int),
        ("interrupted", ctypes.c_void_p),
        ("dense", ctypes.c_int),
    ]


@dataclass(frozen=True, eq=False)
class NativeCall:
    """`dcml_simulate`'s inputs for one problem but its start, made once: C only reads them, so
    calls in several threads share one."""

    lib: Library
    sim: _Sim
    arrays: tuple  # what `sim` points into, kept alive with it
    #: [room for the outputs (doubles), the C array type of a run's buffer]: the last run's size (C
    #: allocates outputs that outgrow it), the type made once (making one costs more than the array).
    buffer: list
    #: the values watched against their limits (`limits.watched`; () with on_limit "ignore")
    limits: tuple = ()


def make_call(problem: SimulationInputs, lib: Library) -> NativeCall:
    """The call for `problem` (a template: its start not needed) with `lib`."""
    acts = problem.actions
    pieces = acts.switches(0.0, problem.t_end)
    starts, ends = _doubles(p[0] for p in pieces), _doubles(p[1] for p in pieces)
    segment_of = (ctypes.c_int * len(pieces))(*[p[2] for p in pieces])
    params = _doubles(problem.numeric.params)
    useg = _doubles(v for row in acts.constant_rows for v in row)
    until = _doubles(s.until for s in acts.segments)
    times = problem.times
    nreq = 0 if times is None else len(times)
    address = ctypes.addressof
    watched = problem.limits
    n = lib.n
    watch_idx = (ctypes.c_int * max(1, len(watched)))(
        *[w.index if w.kind == "configuration" else n + w.index for w in watched]
    )
    watch_lo, watch_hi = _doubles(w.low for w in watched), _doubles(w.high for w in watched)
    algebraic = problem.cache.algebraic_set
    watch_project = any(w.kind == "configuration" and w.index in algebraic for w in watched)
    sim = _Sim(
        address(params), address(starts), address(ends), address(segment_of), address(useg), address(until),
        times.ctypes.data if nreq else None, problem.rtol, problem.atol, problem.step or 0.0,
        len(pieces), len(acts.segments), methods.BY_NAME[problem.method].native, nreq,
        address(watch_idx), address(watch_lo), address(watch_hi), len(watched), int(watch_project),
        int(problem.on_limit == "stop"), _INTERRUPTED_ADDRESS, int(problem.dense),
    )  # fmt: skip
    arrays = (params, starts, ends, segment_of, useg, until, times, watch_idx, watch_lo, watch_hi)
    call = NativeCall(lib, sim, arrays, [], watched)
    _room(call, (nreq + 2 if nreq else 256) * (1 + lib.n + lib.m))
    return call


def _room(call: NativeCall, size: int) -> None:
    """Make the buffer of `call`'s runs hold `size` doubles of outputs (after the start, the failure
    record and the watch records)."""
    n, m = call.lib.n, call.lib.m
    call.buffer[:] = [size, ctypes.c_double * (2 * n + 1 + m + len(call.limits) * (3 + n) + size)]


def loaded(lib: Library) -> bool:
    """Whether `lib` is still this process's library for its sources (a bound call is stale otherwise)."""
    return native_build.find(lib.key) is lib


#: `dcml_simulate`'s question "stop?", a C function pointer to Python made once (see `interrupt`).
_INTERRUPTED = ctypes.CFUNCTYPE(ctypes.c_int)(interrupt.asked)
_INTERRUPTED_ADDRESS = ctypes.cast(_INTERRUPTED, ctypes.c_void_p).value
#: `dcml_simulate`'s counts (outputs, steps, evaluations): the array type made once (making one per call costs more).
_COUNTS = ctypes.c_long * 3


def run(problem: SimulationInputs, call: NativeCall, watch: limits.Watch | None = None) -> RawRun:
    """The whole simulation in one call of `dcml_simulate` (see `runtime/dcml_sim.c`) with `call` (`make_call`): the
    start computed (unless `problem.started`), integrated, and the outputs projected with their
    actions. What left its limits goes to `watch` (made for `call.limits`)."""
    import numpy as np

    lib = call.lib
    n, m = lib.n, lib.m
    cap, buffer = call.buffer
    # the start (projected in place), the failure record, the watch records, then room for the outputs
    values = buffer()
    values[:n] = problem.y0.tolist()
    at = ctypes.addressof(values)
    records = 2 * n + 1 + m
    nwatch, wrec = len(call.limits), 3 + n
    for k in range(nwatch):
        values[records + k * wrec] = math.nan
    fail_at, rec_at, out_at = at + 8 * n, at + 8 * records, at + 8 * (records + nwatch * wrec)
    block, counts = ctypes.c_void_p(), _COUNTS()
    project = problem.cache.projects
    flags = int(project and not problem.started) | (2 if project else 0)
    with interrupt.InterruptWatch():  # Ctrl-C is asked for every 65,536 steps, and raised here
        status = lib.handle.dcml_simulate(
            call.sim, flags, at, fail_at, out_at, cap, ctypes.byref(block), counts, rec_at
        )
    if status == _STATUS_STOPPED:  # (the block's exit raised the interrupt already)
        raise KeyboardInterrupt
    if status in (_STATUS_TOO_MANY, _STATUS_TOO_LONG):
        reached, limit = values[n], problem.t_end
        if status == _STATUS_TOO_MANY:
            raise SimulationError(
                f"native: more than {MAX_OUTPUTS:,} outputs by t={reached:.6g} of t_end={limit:g} (every step of the"
                " solver is one without an output step): give an output step (--dt, outputs=…) or a shorter t_end"
            )
        raise SimulationError(
            f"native: {MAX_STEPS:,} steps reached only t={reached:.6g} of t_end={limit:g}: give a shorter t_end"
            " (or looser tolerances)"
        )
    found = (
        [
            (k, values[records + k * wrec : records + (k + 1) * wrec])
            for k in range(nwatch)
            if values[records + k * wrec] == values[records + k * wrec]
        ]
        if nwatch
        else ()
    )
    if status == _STATUS_LIMIT and counts[0] == 0:  # at the start
        k, record = found[0]
        raise limits.refuse_start(problem, call.limits[k], record[2])
    if status == _STATUS_SINGULAR:
        check_start(problem, values[:n])  # raises: the start is not finite
        raise AssertionError("dcml_simulate found a finite start singular")
    rows = counts[0]
    size = rows * (1 + n + m)
    if block.value:  # the outputs outgrew the buffer: C allocated them
        try:
            data = np.frombuffer((ctypes.c_double * size).from_address(block.value), dtype=float).copy()
        finally:
            lib.handle.dcml_free(block)
        _room(call, size + size // 4)
    else:
        start = records + nwatch * wrec
        data = np.frombuffer(values, dtype=float)[start : start + size]
    t = data[:rows]
    y = data[rows : rows * (1 + n)].reshape(rows, n)
    u = data[rows * (1 + n) :].reshape(rows, m)
    if status == _STATUS_NO_MEMORY:
        raise SimulationError("native: out of memory for the outputs; ask for fewer (an output step)")
    if status in (_STATUS_NONFINITE, _STATUS_TOO_SMALL):
        fail = values[n : 2 * n + 1 + m]
        state = np.array(fail[1 : 1 + n])
        if status == _STATUS_NONFINITE:
            if fail[0] == 0.0:  # the first evaluation of f
                from .engine import singular_start

                raise singular_start(problem, state, list(fail[1 + n :]))
            raise bad_value(problem, "native", float(fail[0]), state, "nonfinite", u=list(fail[1 + n :]))
        t_fail = float(t[-1]) if len(t) else 0.0
        raise bad_value(problem, "native", t_fail, y[-1] if len(y) else state, "required step size is too small")
    if watch is not None:
        for k, record in found:
            watch.left(k, record[0], record[3:], record[1], record[2], None, problem.actions.segment_at(record[0]))
    # a start not `started` gave no algebraic value to check, and C found it finite (else SINGULAR)
    return RawRun(t, y, counts[1], counts[2], u)


# -- propagate ------------------------------------------------------------------------------------------


class BatchKernel:
    """`propagate`'s native kernel for one model and parameter values: `project` and `steps` on
    C-contiguous float arrays, in place. `run_params` (N, p), C-contiguous: a row of parameter values
    for each state instead (the `_p` kernels of the runtime)."""

    def __init__(self, numeric, run_params=None) -> None:
        from .actions import Actions

        model = numeric.model
        models = cache.of(model)
        no_actions = Actions(model.name, models.action_names, (), {}).c_source()
        try:
            self.lib = library(model, models.differential, no_actions)
        except BuildError as error:
            raise SimulationError(f"the native engine is unavailable: {error}; use engine='numpy'") from None
        self.params = models.bound(("native-params", numeric.params), lambda: _doubles(numeric.params))
        self.n, self.m = numeric.n, numeric.m
        self.run_params = run_params

    def project(self, X, U) -> None:
        """Each row of X (N, n) projected in place with its row of U (N, m)."""
        if self.run_params is not None:
            P = self.run_params
            self.lib.handle.dcml_project_rows_p(
                P.ctypes.data, P.shape[1], X.shape[0], X.ctypes.data, U.ctypes.data, self.m
            )
            return
        self.lib.handle.dcml_project_rows(self.params, X.shape[0], X.ctypes.data, U.ctypes.data, self.m)

    def steps(self, X, U, first: int, last: int, per_step: bool, dt: float, method: str, out, threads: int = 1) -> None:
        """Steps first..last-1 of every row of X, in place; the states after each written into
        out[:, first + 1 : last + 1] when out (N, steps + 1, n) is given. With `threads` > 1 the
        rows are split into that many blocks run at once (ctypes lets go of the GIL during a C
        call; each row is computed alone, so the result is the same to the bit)."""
        m, n = self.m, self.n
        total = U.shape[1] if per_step else 0
        base = U.ctypes.data + (first * m * 8 if per_step else 0)
        u_state, u_step = (total * m, m) if per_step else (m, 0)
        traj = None if out is None else out.ctypes.data + (first + 1) * n * 8
        traj_state = 0 if out is None else out.shape[1] * n
        at, code, count = X.ctypes.data, methods.batch(method).native, last - first
        step_rows = self.lib.handle.dcml_step_rows
        P = self.run_params

        def rows(start: int, stop: int) -> None:
            where = (
                at + start * n * 8, base + start * u_state * 8, u_state, u_step, dt, count, code,
                None if traj is None else traj + start * traj_state * 8, traj_state,
            )  # fmt: skip
            if P is None:
                step_rows(self.params, stop - start, *where)
            else:
                p_state = P.shape[1]
                self.lib.handle.dcml_step_rows_p(P.ctypes.data + start * p_state * 8, p_state, stop - start, *where)

        blocks = _blocks(X.shape[0], threads)
        workers = [threading.Thread(target=rows, args=block, daemon=True) for block in blocks[1:]]
        for worker in workers:  # daemon threads: an interrupted caller's exit does not wait for them
            worker.start()
        rows(*blocks[0])
        for worker in workers:
            worker.join()


def _blocks(rows: int, parts: int) -> list[tuple[int, int]]:
    """`rows` split into at most `parts` contiguous (start, stop) blocks of nearly equal size."""
    parts = max(1, min(parts, rows))
    edges = [rows * k // parts for k in range(parts + 1)]
    return list(itertools.pairwise(edges))


#: A batch (N × steps) this large is split over the processors the process may use.
THREADED_BATCH = 200_000


def batch_threads(rows: int, steps: int) -> int:
    """The threads `propagate`'s native path uses by default: the processors this process may run
    on (its affinity), for a batch of at least THREADED_BATCH state-steps and 64 rows a thread."""
    if rows * steps < THREADED_BATCH:
        return 1
    try:
        processors = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not on Linux
        processors = os.cpu_count() or 1
    return max(1, min(processors, rows // 64))
