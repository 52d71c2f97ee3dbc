"""The closed loop in C: the fixed runtime `runtime/dcml_track.c` (package data), which evaluates a
tracking law read as data, around the model's generated C (its RK4 step), built at run time by the
system C compiler into the user's private cache (`simulation.native_build`) and loaded with ctypes.

The library depends on the model only (its sources are the model's C, the runtime and a header naming
the model's step), so every law and every run of a model share one build."""

from __future__ import annotations

import ctypes
import functools
import time
from importlib import resources

import numpy as np

from ..language import facts
from ..language.model import Model
from ..simulation import native, native_build
from .law import TrackingLaw

RUNTIME = "dcml_track.c"


@functools.cache
def runtime() -> str:
    """The C runtime's text (package data)."""
    return resources.files(__package__).joinpath("runtime", RUNTIME).read_text(encoding="utf-8")


def unavailable() -> str | None:
    """None when a C compiler works here, else why not (one line)."""
    return native_build.unavailable()


def sources(model: Model) -> dict[str, str]:
    """The library's files for `model`, by name."""
    lib = facts.get(model, native.MODEL_C)
    header = "\n".join(
        [
            "/* The model's part of the tracking runtime (written by dcml.control.native_loop). */",
            f'#include "{lib.header_name}"',
            f"#define NX {len(model.configs)}",
            f"#define NU_ {len(model.actions)}",
            f"#define STEP_RK4 {lib.functions['step_rk4']}",
            "",
        ]
    )
    return {lib.header_name: lib.header, lib.source_name: lib.source, "dcml_track_model.h": header, RUNTIME: runtime()}


def library(model: Model) -> native_build.Library:
    """The loaded library for `model` (BuildError when it cannot be built, its C generated included)."""
    from ..codegen import GenerationError

    try:
        files = sources(model)
    except GenerationError as error:
        raise native_build.BuildError(f"the model's C code cannot be generated: {error}") from None
    lib = native_build.standalone(files)
    _declare(lib.handle)
    return lib


def _declare(handle: ctypes.CDLL) -> None:
    void, long_, d, i = ctypes.c_void_p, ctypes.c_long, ctypes.c_double, ctypes.c_int
    handle.dcml_track_run.restype = None
    handle.dcml_track_run.argtypes = [void, long_, void, void, void, void, void, void, long_, d, i, long_, long_]
    handle.dcml_track_run.argtypes += [void, void]
    handle.dcml_track_law.restype = None
    handle.dcml_track_law.argtypes = [long_, void, void, void, void, void, void, void, long_, void]


class LawData:
    """A law's arrays as C-contiguous doubles, kept alive for the calls that read them."""

    def __init__(self, law: TrackingLaw) -> None:
        self.law = law
        self.arrays = [np.ascontiguousarray(a, dtype=float) for a in (law.x_ref, law.u_ref, law.gains, law.periods)] + [
            np.ascontiguousarray(a, dtype=float) for a in (law.u_low, law.u_high)
        ]
        # every array needs an address, even an empty one (a model without actions)
        self.arrays = [a if a.size else np.zeros(1) for a in self.arrays]

    def pointers(self) -> list[int]:
        return [a.ctypes.data for a in self.arrays]


def run(
    model: Model, law: TrackingLaw, params, X0: np.ndarray, steps: int, substeps: int
) -> tuple[np.ndarray, np.ndarray, float]:
    """`runs` closed loops in C from the projected starts X0 (runs, n): states (runs, steps + 1, n),
    actions (runs, steps, m) and the seconds the C call took. `params`: (P,) for every run or (runs, P)
    one row each. BuildError when the library cannot be built."""
    lib = library(model)
    n, m = law.x_ref.shape[1], law.u_ref.shape[1]
    X0 = np.atleast_2d(np.asarray(X0, dtype=float))
    runs = X0.shape[0]
    p = np.ascontiguousarray(np.asarray(params, dtype=float))
    stride = p.shape[-1] if p.ndim == 2 else 0
    if p.size == 0:
        p = np.zeros(1)
    X = np.empty((runs, steps + 1, n))
    X[:, 0] = X0
    U = np.empty((runs, steps, m)) if m and steps else np.zeros(1)
    data = LawData(law)
    began = time.perf_counter()
    lib.handle.dcml_track_run(
        p.ctypes.data, stride, *data.pointers(), law.steps, float(law.dt), int(substeps), steps, runs,
        X.ctypes.data, U.ctypes.data,
    )  # fmt: skip
    wall = time.perf_counter() - began
    return X, (U if m and steps else np.zeros((runs, steps, m))), wall


def actions(model: Model, law: TrackingLaw, k: int, x) -> np.ndarray:
    """The law's actions at step k for one state, computed by the C runtime (for the tests)."""
    lib = library(model)
    x = np.ascontiguousarray(x, dtype=float)
    u = np.zeros(max(1, law.u_ref.shape[1]))
    data = LawData(law)
    lib.handle.dcml_track_law(k, x.ctypes.data, *data.pointers(), law.steps, u.ctypes.data)
    return u[: law.u_ref.shape[1]]
