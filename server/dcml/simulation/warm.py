"""The warm native call with few Python frames (issue 24): a prepared simulation (`engine.Prepared`,
native engine) run from a start of floats by one C call, `dcml_run` (`runtime/dcml_sim.c`'s entry
section), its arguments and results in one buffer of doubles allocated per call.

It answers only when nothing needs a word to the user: the start is a dict naming exactly the
differential configurations, or a list or tuple of them in order, every value a finite float, and the
run ends OK with nothing outside its limits and its outputs within the room kept. Anything else (a
bad or unusual start, an error, a crossing, an interrupt asked, outputs that outgrew the room, a
library no longer the loaded one) gives None and the caller's general path runs the call again, which
checks and reports exactly as before: the run is deterministic, so an answer here is the general
path's to the bit (tests/simulation/test_warm_path.py). The price: such a run is integrated twice
(here, then by the general path), which a run that warns of a crossing (on_limit="warn") pays each
time.

Each call allocates its own buffer and the trajectory's arrays are views of it: a later call never
writes into what an earlier one returned, and threads sharing one prepared simulation share nothing
they write.
"""

from __future__ import annotations

import ctypes
import math
import operator
import time
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING

from . import interrupt, native_build
from .trajectory import Trajectory

if TYPE_CHECKING:
    from .engine import Prepared

#: A warm call: the trajectory, or None when the general path is to run the call.
WarmRun = Callable[["Mapping[str, float] | Sequence[float]"], "Trajectory | None"]

_FLOATS = frozenset((float,))


def layout(setup: Prepared) -> tuple | None:
    """(the entry without argtypes, the prepared `dcml_sim_t` by reference, where the counts and the
    outputs begin in a call's buffer, the `project` flags) for `setup`, or None when it has no warm
    call (not native, no differential configuration, a start given with algebraic values, a library
    built before the entry existed)."""
    problem, call = setup.problem, setup.call
    if call is None or setup.engine != "native" or not problem.cache.differential or problem.gives_algebraic:
        return None
    handle = call.lib.handle
    try:  # a function of its own without argtypes: the two pointers go as they are, nothing converted
        entry = handle._FuncPtr(("dcml_run", handle))
    except AttributeError:
        return None
    nd, n, m = len(problem.cache.differential), call.lib.n, call.lib.m
    counts_at = 2 + nd + n
    first = counts_at + 3 + (1 + n + m) + len(call.limits) * (3 + n)
    project = problem.cache.projects
    flags = float(int(project) | (2 if project else 0))  # the start computed in C, the outputs projected
    return entry, ctypes.byref(call.sim), counts_at, first, flags


def runner(setup: Prepared) -> WarmRun | None:
    """The warm call for `setup`, or None when it has none (`layout`)."""
    import numpy as np

    found = layout(setup)
    if found is None:
        return None
    entry, sim, counts_at, first, flags = found
    problem, call = setup.problem, setup.call
    lib = call.lib
    cache = problem.cache
    names = cache.differential_names
    nd, n, m = len(names), lib.n, lib.m
    head = 2 + nd
    pick = operator.itemgetter(*names) if nd > 1 else (lambda given: (given[names[0]],))
    wanted = cache.differential_set
    key, loaded = lib.key, native_build.find
    kept: list = [(None, None)]  # [(the room in doubles, the array type of a call's buffer)], read at once
    isfinite, perf_counter, from_buffer, floats = math.isfinite, time.perf_counter, np.frombuffer, _FLOATS
    watched_call = interrupt.watched_call
    without_start = not problem.with_start
    named = {
        "config_names": cache.config_names,
        "action_names": problem.actions.names,
        "engine": "native",
        "method": problem.method,
        "engine_note": setup.note,
        "model_name": problem.model.name,
        "crossings": (),
    }
    new = object.__new__

    def run(x0: Mapping[str, float] | Sequence[float]) -> Trajectory | None:
        kind = x0.__class__
        if kind is dict:
            if x0.keys() != wanted:
                return None
            z = pick(x0)
        elif kind is list or kind is tuple:
            if len(x0) != nd:
                return None
            z = x0
        else:
            return None
        # every value a float, and finite (a sum that overflows only sends a good start the long way)
        if not (floats.issuperset(map(type, z)) and isfinite(sum(z))) or loaded(key) is not lib:
            return None
        room, array = kept[0]
        if room != call.buffer[0]:  # the room grew (the general path's `_room`): an array type for it
            room = call.buffer[0]
            array = ctypes.c_double * (first + room)
            kept[0] = room, array
        values = array()
        values[:head] = (flags, room, *z)
        started = perf_counter()
        status = watched_call(entry, sim, values)
        wall = perf_counter() - started
        if status:
            return None
        rows, steps, nfev = values[counts_at : counts_at + 3]
        rows = int(rows)
        data = from_buffer(values)
        middle = first + rows * (1 + n)
        t = data[first : first + rows]
        y = data[first + rows : middle].reshape(rows, n)
        u = data[middle : middle + rows * m].reshape(rows, m)
        if without_start:
            t, y, u = t[1:], y[1:], u[1:]
        trajectory = new(Trajectory)  # the dataclass's fields set directly (its __init__ costs 1 µs more)
        trajectory.__dict__ = fields = named.copy()
        fields["t"], fields["y"], fields["u"], fields["wall_time"] = t, y, u, wall
        fields["steps"], fields["nfev"], fields["extra"] = int(steps), int(nfev), {}
        return trajectory

    return run


__all__ = ["WarmRun", "layout", "runner"]
