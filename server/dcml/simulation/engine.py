"""`simulate`: check the inputs once, choose the engine, run it, and report every configuration and
action at each output."""

from __future__ import annotations

import math
import operator
import os
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

from ..language.model import Model
from . import limits, methods, native, native_build
from .actions import Actions
from .cache import KEEP, NO_KEY, key_of
from .inputs import RawRun, SimulationInputs, model_cache, template
from .simulation_error import SimulationError
from .trajectory import Trajectory
from .warm import WarmRun, runner

ENGINES = ("auto", "native", "scipy")
_NUMBER_TYPES = frozenset((float, int))


def simulate(
    model: Model,
    x0: Mapping[str, float] | Sequence[float],
    actions: Actions | Mapping[str, float | str] | Sequence[tuple[float, Mapping[str, float | str]]],
    t_end: float,
    *,
    params: Mapping[str, float] | Sequence[float] | None = None,
    method: str = "auto",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    outputs: float | Sequence[float] | None = None,
    engine: str = "auto",
    on_limit: str = "stop",
    dense: bool = True,
) -> Trajectory:
    """Simulate `model` from `x0` (the differential configurations, by name or in order; algebraic
    ones may be given and must agree) under `actions` from t = 0 to `t_end`.

    `params` by name (the model's defaults fill the rest) or in PARAM order. `method`: "auto"
    (RK45), "RK45", "DOP853", "RK23", "LSODA", "Radau", "BDF" (SciPy) or "RK4" (fixed step, the
    output step). `outputs`: None (every solver step), an output step, or a list of times.
    `dense`: an adaptive method takes the steps its tolerances allow and computes each output time
    from its interpolant (as SciPy's dense output: RK45's quartic; True, the default), or, with False,
    lands a step exactly on each output time (more evaluations of f). A schedule's switch always ends
    a step and restarts the solver; RK4's step is the output step either way.
    `engine`: "native" (the model's C code and a C integrator, built once and cached), "scipy", or
    "auto" (native when a C compiler works and the method is one it has, else SciPy; the
    trajectory's `engine` and `engine_note` say which and why).

    Limits (`phi in [-0.6, 0.6]`, `v in [-0.8, 0.8]`): a start or a constant action outside them is
    refused; a configuration (not periodic) or an expression action that leaves them during the
    run is found after the step it happens in, and the time located (`dcml.simulation.limits`).
    `on_limit`: "stop" (raise `LimitError`, whose `trajectory` ends at the crossing), "warn" (a
    `LimitWarning`, and `Trajectory.crossings`) or "ignore". Raises SimulationError.

    `prepare` checks every input but the start once, for calls that change only `x0` or `params`."""
    if engine not in ENGINES:  # `prepare`'s check; `_setup` called directly: one call less on the warm path
        raise _unknown_engine(engine)
    setup = _setup(model, actions, t_end, params, method, rtol, atol, outputs, engine, on_limit, dense)
    run = setup.warm
    if run is not None:
        found = run(x0)
        if found is not None:
            return found
    return _simulate(setup, x0)


def prepare(
    model: Model,
    actions: Actions | Mapping[str, float | str] | Sequence[tuple[float, Mapping[str, float | str]]],
    t_end: float,
    *,
    params: Mapping[str, float] | Sequence[float] | None = None,
    method: str = "auto",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    outputs: float | Sequence[float] | None = None,
    engine: str = "auto",
    on_limit: str = "stop",
    dense: bool = True,
) -> Prepared:
    """`simulate`'s inputs but the start, checked once and the engine chosen (its library built):
    `prepare(...).simulate(x0)` is `simulate(model, x0, ...)` to the bit, without keying or checking
    the other inputs again (a sweep's or a planner's many starts); `.simulate(x0, params=p)` runs
    with other parameter values (prepared once per values). SimulationError
    as `simulate` raises it."""
    if engine not in ENGINES:
        raise _unknown_engine(engine)
    return _setup(model, actions, t_end, params, method, rtol, atol, outputs, engine, on_limit, dense)


def _unknown_engine(engine: object) -> SimulationError:
    return SimulationError(f"unknown engine `{engine}`; choose one of {', '.join(ENGINES)}")


def _simulate(setup: Prepared, x0: Mapping[str, float] | Sequence[float]) -> Trajectory:
    """The run of `setup` from `x0` (see `simulate`)."""
    import numpy as np

    problem = setup.problem.at(x0)
    if setup.engine == "native" and not problem.gives_algebraic:
        return _timed(problem, setup)  # C computes the start and checks f there: no NumPy arithmetic here
    with np.errstate(all="ignore"):  # bad values are found and reported, not warned about
        problem = problem.start()
        if setup.engine != "native":  # the native engine checks f at the start as its first evaluation
            _check_rates(problem)
        return _timed(problem, setup)


def _timed(problem: SimulationInputs, setup: _Setup) -> Trajectory:
    """The run (its wall time measured) as a trajectory; what left its limits reported."""
    chosen = setup.engine
    watch = limits.watch(problem)
    started = time.perf_counter()
    raw = native.run(problem, setup.call, watch) if chosen == "native" else _run(problem, chosen, watch)
    wall = time.perf_counter() - started
    trajectory = _trajectory(problem, raw, chosen, setup.note, wall)
    if watch is None:
        return trajectory
    watch.finish()
    trajectory.crossings = tuple(watch.crossings)
    if watch.stopped is None:
        for crossing in trajectory.crossings:  # seen where `simulate` was called
            warnings.warn(
                crossing.message, limits.LimitWarning, stacklevel=4
            )  # simulate or Prepared.simulate, _simulate, here
        return trajectory
    if watch.stop_state is not None:  # the last row: the crossing
        import numpy as np

        y, u = watch.observe(watch.stopped.time, watch.stop_state)
        keep = trajectory.t < watch.stopped.time
        trajectory.t = np.append(trajectory.t[keep], watch.stopped.time)
        trajectory.y = np.vstack([trajectory.y[keep], np.asarray(y, dtype=float)])
        trajectory.u = np.vstack([trajectory.u[keep], np.asarray(u, dtype=float).reshape(1, -1)])
    raise limits.LimitError(watch.stopped, trajectory)


@dataclass(frozen=True, eq=False)
class Prepared:
    """A simulation's inputs but its start, checked, with the engine chosen (and the native
    call's arrays made): kept in the model's cache, so that calls changing only the start (a
    planner's, a sweep's) check and build nothing twice; `prepare` gives it to a caller."""

    problem: SimulationInputs  # a template: no start yet
    engine: str
    note: str | None
    call: native.NativeCall | None
    #: parameter values' key -> this setup with those values (`simulate(x0, params=…)`)
    others: dict = field(default_factory=dict, repr=False)
    #: the warm call with few frames (`warm.runner`; None: the general path only)
    warm: WarmRun | None = field(default=None, repr=False)
    #: [(the last parameter values' snapshot, `with_params`'s answer for them)]: a repeat is not keyed
    recent: list = field(default_factory=lambda: [None], repr=False)

    def __post_init__(self) -> None:
        if self.call is not None and self.warm is None:
            object.__setattr__(self, "warm", runner(self))

    def simulate(
        self, x0: Mapping[str, float] | Sequence[float], *, params: Mapping[str, float] | Sequence[float] | None = None
    ) -> Trajectory:
        """`simulate` of these inputs from `x0`, with `params` instead of the prepared values when given."""
        setup = self if params is None else self.with_params(params)
        run = setup.warm
        if run is not None:
            found = run(x0)
            if found is not None:
                return found
        if not _current(setup):  # its library is no longer this process's: the call made again with the loaded one
            setup = Prepared(
                setup.problem, setup.engine, setup.note, native.make_call(setup.problem, native.prepare(setup.problem))
            )
        return _simulate(setup, x0)

    def with_params(self, params: Mapping[str, float] | Sequence[float] | None) -> Prepared:
        """These inputs with other parameter values (the model's defaults filling the others, as
        `simulate` binds them), prepared once per values: only the compiled model and the native
        call's parameter array change."""
        recent = self.recent[0]
        if recent is not None and _same(recent[0], params):
            return recent[1]
        key = key_of(params)
        found = self.others.get(key) if key is not NO_KEY else None
        if found is None:
            from .inputs import numeric_model

            problem = replace(self.problem, numeric=numeric_model(self.problem.model, params))
            call = None if self.call is None else native.make_call(problem, self.call.lib)
            found = Prepared(problem, self.engine, self.note, call)
            if key is not NO_KEY:
                if len(self.others) >= KEEP:
                    self.others.clear()
                self.others[key] = found
        seen = _snapshot(params)
        if seen is not _NONE:
            self.recent[0] = (seen, found)
        return found

    __call__ = simulate


_Setup = Prepared


def _setup(
    model, actions, t_end, params, method, rtol, atol, outputs, engine: str, on_limit: str, dense: bool = True
) -> _Setup:
    """The setup for these inputs, from the model's cache when they were seen before with the same
    compiler (`$CC`, `$PATH`) and its library is still the loaded one; the last one without even the
    key when the inputs repeat the last call's (`_LAST`)."""
    environ = _compiler_environ()
    plain = (
        _NUMBER_TYPES.issuperset(map(type, (t_end, rtol, atol)))
        and method.__class__ is str
        and on_limit.__class__ is str
        and dense.__class__ is bool
    )
    last = _LAST[0]
    if plain and last is not None and last[0] is model:
        _, seen, params_seen, actions_seen, outputs_seen, setup = last
        if (
            seen == (t_end, rtol, atol, method, engine, on_limit, dense, *environ)
            and _same(params_seen, params)
            and _same(actions_seen, actions)
            and _same(outputs_seen, outputs)
            and (setup.call is None or native_build.find(setup.call.lib.key) is setup.call.lib)
        ):
            return setup
    models = model_cache(model)
    scalars = t_end, rtol, atol, method
    if not (_NUMBER_TYPES.issuperset(map(type, scalars[:3])) and method.__class__ is str):
        scalars = key_of(*scalars)  # else as they are: an int and a float give one result (bool is refused)
    policy = on_limit if on_limit.__class__ is str else key_of(on_limit)  # `template` checks it
    key = (key_of(params, actions, outputs), scalars, engine, policy, *environ)
    if dense is not True:  # the common case keeps the key as it was
        key = (*key, key_of(dense))
    if NO_KEY in key:
        key = NO_KEY

    def make() -> _Setup:
        import numpy as np

        with np.errstate(all="ignore"):
            problem = template(
                model,
                actions,
                t_end,
                params=params,
                method=method,
                rtol=rtol,
                atol=atol,
                outputs=outputs,
                on_limit=on_limit,
                dense=dense,
            )
        chosen, note, lib = _choose(problem, engine)
        call = native.make_call(problem, lib) if chosen == "native" else None
        return Prepared(problem, chosen, note, call)

    setup = models.bound(key, make, _current)
    if plain:
        seen = _snapshot(actions)
        seen = (_snapshot(params), seen, _snapshot(outputs, numbers_equal=True)) if seen is not _NONE else (_NONE,)
        if _NONE not in seen:
            _LAST[0] = (model, (t_end, rtol, atol, method, engine, on_limit, dense, *environ), *seen, setup)
    return setup


#: The last setup `_setup` gave, with its model (compared by identity), its scalar inputs and the
#: snapshots of its other inputs (`_snapshot`): a call that repeats them (a loop over starts) skips the
#: model's cache and the key (8-12 µs on the differential drive's warm call). One tuple: threads read
#: and replace it whole.
_LAST: list = [None]
_IS, _EQUAL, _DICT, _PAIRS, _NONE = "is", "equal", "dict", "pairs", ("none",)
#: what a dict's values may be for its snapshot: immutable, so the same objects are the same values
_IMMUTABLE = frozenset((float, int, str))


def _snapshot(value: object, numbers_equal: bool = False) -> tuple:
    """What `_same` compares a later input with: the object itself (None, an `Actions`: immutable),
    a number of its type, a dict's names and its value objects (floats, ints, text: compared by
    identity, as equal numbers may differ in type or a zero's sign), with `numbers_equal` (the output
    times, where equal numbers give equal times) a copy of a list or tuple of floats, a schedule's
    pairs (each end by value and type, each row as a dict); _NONE when there is none this cheap."""
    kind = value.__class__
    if value is None or kind is Actions:
        return (_IS, value)
    if kind is float or kind is int:
        return (_EQUAL, kind, value)
    if kind is dict and _STR.issuperset(map(type, value)) and _IMMUTABLE.issuperset(map(type, value.values())):
        return (_DICT, kind, tuple(value), tuple(value.values()))
    if numbers_equal and (kind is list or kind is tuple) and value and _FLOAT.issuperset(map(type, value)):
        return (_EQUAL, kind, kind(value))
    if (kind is list or kind is tuple) and value and _TUPLE.issuperset(map(type, value)):  # a schedule
        parts = []
        for pair in value:  # (until: a number, not a zero of either sign; its row: a dict as above)
            until, row = pair if len(pair) == 2 else (None, None)
            row = _snapshot(row)
            if until.__class__ not in _NUMBER_TYPES or until == 0 or row[0] is not _DICT:
                return _NONE
            parts.append((until.__class__, until, row))
        return (_PAIRS, kind, tuple(parts))
    return _NONE


_FLOAT, _STR, _TUPLE = frozenset((float,)), frozenset((str,)), frozenset((tuple,))


def _same(seen: tuple, value: object) -> bool:
    """Whether `value` gives what the input `seen` was taken of gives (`_snapshot`)."""
    tag = seen[0]
    if tag is _IS:
        return value is seen[1]
    if value.__class__ is not seen[1]:
        return False
    if tag is _DICT:
        return tuple(value) == seen[2] and all(map(operator.is_, value.values(), seen[3]))
    if tag is _PAIRS:
        parts = seen[2]
        if len(value) != len(parts):
            return False
        for pair, (kind, until, row) in zip(value, parts, strict=True):
            if pair.__class__ is not tuple or len(pair) != 2 or pair[0].__class__ is not kind or pair[0] != until:
                return False
            if not _same(row, pair[1]):
                return False
        return True
    return value == seen[2]


#: `os.environ`'s own mapping (encoded names and values) where it has one (POSIX): read directly, as
#: `os.environ.get` costs 1-2 µs a call (a missing name raises and catches a KeyError inside)
_ENVIRON_DATA = getattr(os.environ, "_data", None)
_CC, _PATH = (os.environ.encodekey("CC"), os.environ.encodekey("PATH")) if _ENVIRON_DATA is not None else (0, 0)


def _compiler_environ() -> tuple:
    """($CC, $PATH), which choose the compiler: a setup is kept per these values."""
    environ = os.environ
    data = _ENVIRON_DATA
    if data is not None and getattr(environ, "_data", None) is data:
        return data.get(_CC), data.get(_PATH)
    return environ.get("CC"), environ.get("PATH")


def _current(setup: _Setup) -> bool:
    return setup.call is None or native.loaded(setup.call.lib)


def _check_rates(problem: SimulationInputs) -> None:
    """f must be finite at the initial state (e.g. BART with both units at one point is singular)."""
    from .inputs import actions_at

    scalar = problem.scalar()
    y0 = problem.y0.tolist()
    u = actions_at(problem, 0.0, y0, scalar)
    isfinite = math.isfinite
    if not (all(isfinite(v) for v in scalar.f(y0, u)) and all(isfinite(v) for v in u)):
        raise singular_start(problem, problem.y0, u)


def singular_start(problem: SimulationInputs, y0, u) -> SimulationError:
    """The error for a start where f (or an action) is not finite."""
    from .diagnose import diagnose

    found = diagnose(problem, 0.0, y0, "nonfinite", u=u)
    # an action that is not finite is its expression's fault, not the model's
    message = found.text if found.cause == "action" else "the initial state is singular: " + found.text
    return SimulationError(message, equation=found.equation, time=found.time, state=found.state)


def _choose(problem: SimulationInputs, engine: str) -> tuple[str, str | None, native.Library | None]:
    """(engine, why, the native library when native): the library is built here, before the clock."""
    method = problem.method
    fixed = methods.BY_NAME[method].fixed  # a fixed step runs in NumPy without the native engine
    python_engine = "numpy" if fixed else "scipy"
    if engine == "scipy":
        return python_engine, None, None
    if engine == "auto" and method not in methods.NATIVE:
        return "scipy", f"the native engine has no {method}: used SciPy", None
    if method not in methods.NATIVE:
        raise SimulationError(
            f"the native engine has {', '.join(methods.NATIVE)}, not {method}: use engine='scipy' for {method}"
        )
    command = native.compiler()
    why = native.unavailable(command)
    if why is None:
        try:
            lib = native.prepare(problem, command)
        except native.BuildError as error:
            why = str(error)
        else:
            return "native", ("a C compiler works: used the native engine" if engine == "auto" else None), lib
    if engine == "native":
        raise SimulationError(f"the native engine is unavailable: {why}; use engine='scipy'")
    return python_engine, f"native engine unavailable ({why}): used {'NumPy' if fixed else 'SciPy'}", None


def _run(problem: SimulationInputs, engine: str, watch: limits.Watch | None) -> RawRun:
    if engine == "numpy":
        from .batch import run_fixed_step

        return run_fixed_step(problem, watch)
    from .scipy_engine import run

    return run(problem, watch)


def _trajectory(problem: SimulationInputs, raw: RawRun, engine: str, note: str | None, wall: float) -> Trajectory:
    """Every configuration (algebraic ones from `project`) and the actions at each output (the
    native engine's outputs come so already)."""
    import numpy as np

    t, y, u = raw.t, raw.y, raw.u
    if not problem.with_start:
        t, y = t[1:], y[1:]
        u = None if u is None else u[1:]
    if u is None:
        t, y = np.ascontiguousarray(t), np.ascontiguousarray(y)
        acts = problem.actions
        segments = acts.segments
        if len(segments) == 1:
            segment_of = np.zeros(len(t), dtype=np.intc)
        else:
            segment_of = np.searchsorted([s.until for s in segments], t, side="right")
            np.minimum(segment_of, len(segments) - 1, out=segment_of)
        u = _actions(problem, t, y, segment_of)
        if problem.cache.projects and len(t):
            y = problem.numeric.project(y, u)
    return Trajectory(
        t=t,
        y=y,
        u=u,
        config_names=problem.config_names,
        action_names=problem.actions.names,
        engine=engine,
        method=problem.method,
        steps=raw.steps,
        nfev=raw.nfev,
        wall_time=wall,
        engine_note=note,
        model_name=problem.model.name,
    )


def _actions(problem: SimulationInputs, t, y, segment_of):
    """The actions at each output (t, raw state y): a constant segment's rows at once; an
    expression's stage by stage, each stage reading the states projected with the actions known."""
    import numpy as np

    numeric = problem.numeric
    acts = problem.actions
    u = np.empty((len(t), numeric.m))
    p = numeric.params
    evaluators = acts.evaluators()
    constants = acts.constants()
    for index, segment in enumerate(acts.segments):
        rows = np.flatnonzero(segment_of == index) if len(acts.segments) > 1 else slice(None)  # (a slice: no copies)
        u[rows] = constants[index]
        if segment.constant or not len(t[rows]):
            continue
        functions = evaluators[index]
        for needs_state, indices in segment.stages:
            states = numeric.project(y[rows], u[rows]) if needs_state else y[rows]
            times = t[rows].tolist()
            for i in indices:
                u[rows, i] = [functions[i](tk, state, p) for tk, state in zip(times, states, strict=True)]
    return u


__all__ = ["ENGINES", "Prepared", "SimulationError", "prepare", "simulate"]
