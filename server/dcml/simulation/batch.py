"""`propagate`: N states at once through fixed steps (RK4 or Euler), for sampling-based planners.

Each step moves every configuration by the method's combination of f over the whole configuration
vector, then `project` recomputes the algebraic configurations and wraps the periodic ones: the
state after every step is consistent. The NumPy path runs the generated batch functions
(`dcml.numeric`); the native path a C kernel in the same run-time-built library as the native
integrator, one call for all states and steps.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from ..extras import missing_extra
from ..language.model import Model
from . import methods
from .simulation_error import SimulationError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .inputs import RawRun, SimulationInputs
    from .limits import Watch

BATCH_METHODS = methods.BATCH
BATCH_ENGINES = ("auto", "numpy", "native")
#: The most states × steps one call takes (at ~0.15 µs a state-step for BART in C, about 4 hours):
#: every input is bounded before work starts, and a longer run is better split by the caller.
MAX_STATE_STEPS = 10**11


def propagate(
    model: Model,
    X0: ArrayLike,
    U: ArrayLike,
    dt: float,
    steps: int,
    *,
    params: Mapping[str, float] | Sequence[float] | None = None,
    method: str = "rk4",
    engine: str = "auto",
    trajectory: bool = False,
    progress: bool | None = None,
    threads: int | None = None,
    run_params: ArrayLike | None = None,
):
    """States after `steps` fixed steps of `dt`: X0 (N, n) every configuration (algebraic ones are
    recomputed), U (N, m) held, or (N, steps, m) one action per step (a single (m,) or (n,) row is
    broadcast). Returns (N, n), or (N, steps + 1, n) with `trajectory` (the start included).
    `engine`: "numpy", "native" or "auto" (native when a C compiler works). Non-finite values are
    not errors here: a state that meets one stays NaN, for the planner to discard; nor are limits
    (`simulate` keeps them): a planner judges its states by its own bounds.
    `progress`: a progress bar on standard error — None (auto: only when standard error is a
    terminal and the batch is long, N × steps ≥ LONG_RUN, once it has run PROGRESS_AFTER seconds),
    True (always) or False (never). The steps then run in chunks, with the same results.
    `threads`: how many threads the native path runs the states on (None: the processors this
    process may use, for a batch of N × steps ≥ 200,000; 1: the calling thread only). The result
    is the same to the bit whatever the number; the NumPy path runs on the calling thread.
    `run_params`: (N, p) parameter values in PARAM order, one row for each state (a Monte Carlo's
    draws), each within the parameters' limits; `params` is then not given. The native path reads
    each state's row; the NumPy path steps the states of each distinct row together."""
    import numpy as np

    from .inputs import numeric_model

    if method not in BATCH_METHODS:
        raise SimulationError(f"unknown method `{method}` for propagate; choose {' or '.join(BATCH_METHODS)}")
    if engine not in BATCH_ENGINES:
        raise SimulationError(f"unknown engine `{engine}` for propagate; choose one of {', '.join(BATCH_ENGINES)}")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
        raise SimulationError(f"steps={steps!r} must be a whole number ≥ 0")
    if isinstance(dt, bool) or not isinstance(dt, int | float) or not np.isfinite(dt) or dt <= 0:
        raise SimulationError(f"dt={dt!r} must be a finite number > 0")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise SimulationError(f"threads={threads!r} must be a whole number ≥ 1 (or None: the processors available)")
    if progress not in (None, True, False):
        raise SimulationError(f"progress={progress!r}: give None (on a terminal, for long runs), True or False")
    if run_params is not None and params is not None:
        raise SimulationError("give params (one set for every state) or run_params (a row per state), not both")
    numeric = numeric_model(model, params)
    n, m = numeric.n, numeric.m
    X = np.atleast_2d(_numbers(X0, "X0", f"(N, {n})"))
    if X.ndim != 2 or X.shape[1] != n:
        raise SimulationError(f"X0 must have shape (N, {n}) (every configuration of `{model.name}`), got {X.shape}")
    N = X.shape[0]
    P = None if run_params is None else _run_params(model, run_params, N)
    if N * steps > MAX_STATE_STEPS:
        raise SimulationError(
            f"{N:,} states × {steps:,} steps is {N * steps:,} state-steps, more than one propagate call takes"
            f" ({MAX_STATE_STEPS:,}, hours of work): split the states or the steps over several calls (the"
            " states one call returns are the start of the next)"
        )
    U = _numbers(U, "U", f"({N}, {m}) or ({N}, {steps}, {m})")
    if U.shape == (m,):  # one row for every state
        U = np.broadcast_to(U, (N, m))
    if U.ndim == 2 and U.shape == (N, m):
        per_step = False
    elif U.ndim == 3 and U.shape == (N, steps, m):
        per_step = True
    else:
        raise SimulationError(f"U must have shape ({N}, {m}) or ({N}, {steps}, {m}), got {U.shape}")
    stepper = None
    if engine == "auto" or engine == "native":
        from . import native

        why = native.unavailable()
        if why is None:
            stepper = native.BatchKernel(numeric, P)
        elif engine == "native":
            raise SimulationError(f"the native engine is unavailable: {why}; use engine='numpy'")
    if P is not None and stepper is None:  # NumPy: the states of each distinct row of parameters together
        return _numpy_groups(numeric, X, U, P, per_step, float(dt), steps, method, trajectory)
    X = np.array(X, dtype=float, order="C")  # a copy: moved in place
    U = np.ascontiguousarray(U, dtype=float)
    out = _trajectory_array(N, steps, n) if trajectory else None
    # the start, projected with the first step's actions (zeros when there is no step)
    U0 = U if not per_step else np.ascontiguousarray(U[:, 0]) if steps else np.zeros((N, m))
    bar = _progress_bar(progress, N, steps, "native" if stepper else "numpy")
    if stepper is not None and threads is None:
        threads = native.batch_threads(N, steps)
    try:
        with np.errstate(all="ignore"):
            if stepper is not None:
                stepper.project(X, U0)
            else:
                X = numeric.project(X, U0)
            if out is not None:
                out[:, 0] = X
            chunk = max(1, steps if bar is None else -(-steps // PROGRESS_CHUNKS))
            if stepper is not None:  # Python sees Ctrl-C between C calls only: keep each call short
                chunk = min(chunk, max(1, NATIVE_CHUNK // max(1, N)))
            for first in range(0, steps, chunk):
                last = min(steps, first + chunk)
                if stepper is not None:
                    stepper.steps(X, U, first, last, per_step, float(dt), method, out, threads or 1)
                else:
                    X = _numpy_steps(numeric, X, U, first, last, per_step, float(dt), method, out)
                if bar is not None:
                    bar.update(last - first)
    finally:
        if bar is not None:
            bar.close()
    return out if trajectory else X


def _numpy_groups(numeric, X, U, P, per_step: bool, dt: float, steps: int, method: str, trajectory: bool):
    """`propagate`'s NumPy path with run_params: the generated kernels of each distinct row of
    parameters on its states (one call per row and step: slow for many distinct rows)."""
    import numpy as np

    rows, which = np.unique(P, axis=0, return_inverse=True)
    which = which.reshape(-1)
    N, n = X.shape
    found = np.empty((N, steps + 1, n) if trajectory else (N, n))
    with np.errstate(all="ignore"):
        for g, row in enumerate(rows):
            mine = np.flatnonzero(which == g)
            own = numeric.with_params(row.tolist())
            u = U[mine]
            x = own.project(X[mine], u if not per_step else u[:, 0] if steps else np.zeros((len(mine), numeric.m)))
            out = np.empty((len(mine), steps + 1, n)) if trajectory else None
            if out is not None:
                out[:, 0] = x
            x = _numpy_steps(own, x, u, 0, steps, per_step, dt, method, out)
            found[mine] = out if trajectory else x
    return found


def _run_params(model: Model, values: ArrayLike, N: int):
    """`run_params` as a C-contiguous (N, p) float array, each value within its parameter's limits
    (the binder's rule, `values.inside`), or SimulationError naming the first that is not."""
    import numpy as np

    from ..language import values as binder

    names = [p.name for p in model.params]
    P = np.ascontiguousarray(_numbers(values, "run_params", f"({N}, {len(names)})"))
    if P.shape != (N, len(names)):
        raise SimulationError(
            f"run_params must have shape ({N}, {len(names)}) (a row of {model.name}'s parameters"
            f" {', '.join(names) or '(none)'} for each state), got {P.shape}"
        )
    for j, decl in enumerate(model.params):
        low, high = decl.range if decl.range is not None else (-np.inf, np.inf)
        column = P[:, j]
        bad = np.flatnonzero(~((column >= low) & (column <= high)) | ~np.isfinite(column))
        if len(bad):
            i = int(bad[0])
            error = binder.limit_error("parameter", decl.name, float(column[i]), low, high, binder.INSIDE)
            if not np.isfinite(column[i]):
                error = binder.ValuesError("parameter", decl.name, "number", f"`{decl.name}` = {column[i]}")
            raise SimulationError(f"run_params[{i}]: {error}")
    return P if names else None  # no parameters: nothing to read per state


#: The most state-steps (N × steps) one call of the native kernel makes (some milliseconds): Ctrl-C
#: is seen between calls, so 10^12 steps in one call ignored it for minutes. The result is the same
#: to the bit in any chunks.
NATIVE_CHUNK = 1 << 18


def _trajectory_array(N: int, steps: int, n: int):
    """The (N, steps + 1, n) array of `trajectory=True`, or SimulationError saying how much memory
    it needs when that is more than this machine has (np.empty would promise it, and the process be
    killed once the pages are written)."""
    import numpy as np

    size = N * (steps + 1) * n * 8
    physical = _physical_memory()
    shape = f"({N:,}, {steps + 1:,}, {n}) doubles"
    if physical is not None and size > physical:
        raise SimulationError(
            f"trajectory=True needs {_bytes(size)} for {shape}, more than the {_bytes(physical)} of memory available:"
            " propagate fewer states or steps, or keep only the end states (trajectory=False)"
        )
    try:
        return np.empty((N, steps + 1, n))
    except (MemoryError, ValueError):
        raise SimulationError(
            f"trajectory=True needs {_bytes(size)} for {shape}, which cannot be allocated: propagate fewer"
            " states or steps, or keep only the end states (trajectory=False)"
        ) from None


def _physical_memory() -> int | None:
    """The memory a new allocation can have: Linux's MemAvailable, else the machine's physical memory."""
    import os

    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None


def _bytes(size: float) -> str:
    if size < 1000:
        return f"{int(size)} bytes"
    for unit in ("kB", "MB", "GB", "TB"):
        size /= 1000
        if size < 1000:
            return f"{size:.3g} {unit}"
    return f"{size / 1000:.3g} PB"


def _numbers(value: ArrayLike, name: str, shape: str):
    """`value` as a float array, or SimulationError saying what `name` must be."""
    import numpy as np

    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise SimulationError(f"{name} must be an array of numbers of shape {shape}, not {value!r:.60}") from None


#: A batch this long (N × steps) shows a progress bar on a terminal when `progress` is None...
LONG_RUN = 1_000_000
#: ...once it has run this long (seconds), in this many chunks.
PROGRESS_AFTER = 0.5
PROGRESS_CHUNKS = 100


def _progress_bar(progress: bool | None, N: int, steps: int, engine: str):
    """A tqdm bar on standard error, or None (see `propagate`)."""
    import sys

    if progress is False or steps == 0:
        return None
    stream = sys.stderr
    if progress is None:
        try:
            terminal = stream is not None and stream.isatty()
        except (ValueError, OSError):  # a closed stream
            terminal = False
        if not terminal or N * steps < LONG_RUN:
            return None
    try:
        from tqdm import tqdm
    except ImportError:
        if progress:
            raise SimulationError(missing_extra("progress=True (tqdm)", "sim")) from None
        return None
    return tqdm(
        total=steps,
        desc=f"propagate {N} states ({engine})",
        unit="step",
        file=stream,
        delay=0.0 if progress else PROGRESS_AFTER,
        leave=False,
        dynamic_ncols=True,
    )


def _numpy_steps(numeric, X, U, first: int, last: int, per_step: bool, dt: float, method: str, out):
    """Steps first..last-1 of every state with NumPy (see `propagate`): the generated batched step
    kernel of the method (`step_rk4_batch`, …), which projects after the step; the states after them."""
    kernel = numeric.step_kernel(methods.batch(method).kernel)
    u = U
    for k in range(first, last):
        if per_step:
            u = U[:, k]
        X = kernel(X, u, dt)
        if out is not None:
            out[:, k + 1] = X
    return X


def run_fixed_step(problem: SimulationInputs, watch: Watch | None = None) -> RawRun:
    """`simulate` with method RK4 without the native engine: the same fixed steps on one state as
    the native engine's (the actions evaluated at each stage's time and state, in the piece's
    segment), outputs and switches landed on exactly; `watch` (a `limits.Watch`) hears every step
    and stops the run when it says so."""
    import numpy as np

    from .diagnose import bad_value
    from .inputs import RawRun

    acts, scalar, p = problem.actions, problem.scalar(), problem.numeric.params
    h = problem.step
    step_of = fixed_step(problem.method)
    y = problem.y0.copy()
    times, states = [0.0], [y.copy()]
    steps = 0
    requested = problem.times.tolist()
    for start, end, segment in acts.switches(0.0, problem.t_end):

        def rate(t: float, y, segment: int = segment):
            u = acts.values(segment, t, y, p, scalar.project)
            return np.asarray(scalar.f(y, u), dtype=float), u

        t = start
        if watch is not None and start > 0 and watch.step(start, y, start, y, segment):
            return RawRun(np.array(times), np.array(states), steps, 4 * steps)
        stops = [x for x in requested if start < x < end] + [end]
        for stop in stops:
            while t < stop:
                step = h if t + h < stop - 1e-9 * h else stop - t
                new, u = step_of(rate, t, y, step)
                if not np.all(np.isfinite(new)):
                    raise bad_value(problem, "numpy", t, y, "nonfinite", u=u)
                before = t, y
                y, t = new, (stop if step == stop - t else t + step)
                steps += 1
                if watch is not None and watch.step(before[0], before[1], t, y, segment):
                    return RawRun(np.array(times), np.array(states), steps, 4 * steps)
            if stop in requested:
                times.append(t)
                states.append(y.copy())
    return RawRun(np.array(times), np.array(states), steps, 4 * steps)


@functools.cache
def fixed_step(method: str):
    """The fixed step of `method` (a `methods.Method` name with a kernel) on one state whose rates vary
    along the step: `step(rate, t, y, h)` -> (y⁺, the actions at the step's start), `rate(t, y)`
    giving (f, the actions). Printed from the registered tableau (`dcml.codegen.python.fixed_step`),
    in the operations of every generated step (not projected: the integrated values stay continuous;
    outputs are projected)."""
    from ..codegen.python import fixed_step as source

    kernel = methods.BY_NAME[method].kernel
    namespace: dict[str, Any] = {}  # exec's globals: whatever the generated text defines
    exec(compile(source(kernel, "step"), f"<dcml {kernel}>", "exec"), namespace)  # our own generated text
    return namespace["step"]
