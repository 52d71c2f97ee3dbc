"""A simulation's inputs, checked once and shared by the engines: the compiled model, parameter
values, the consistent initial state, the actions, the output times and the tolerances."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from math import isfinite
from typing import TYPE_CHECKING, TypeAlias, TypeVar

from ..language import facts
from ..language import values as binder
from ..language.model import Model
from ..language.suggest import closest
from . import limits, methods
from .actions import Actions
from .cache import ModelCache, of
from .simulation_error import SimulationError, describe_state

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from ..numeric import NumericModel
    from .actions import ActionSpec

T = TypeVar("T")
#: A vector of numbers (a state, a row of actions): a list, or a row of an array.
Vector: TypeAlias = "Sequence[float] | NDArray[np.float64]"

#: The most outputs (and RK4 steps) a simulation asks for: 5e6 rows of BART's 14 columns are 560 MB.
#: Without an output step every solver step is an output, and a run stops with an error past this.
MAX_OUTPUTS = 5_000_000
#: The most steps a simulation takes (with an output step, the steps between outputs are not kept).
MAX_STEPS = 10 * MAX_OUTPUTS
#: The latest end time: there a double still resolves 1.2e-7 s (t_end = 1e300 without an output step
#: ran until memory ran out; the steps of a solver cannot be shorter than the resolution of t).
MAX_T_END = 1e9


@dataclass(slots=True)
class SimulationInputs:
    model: Model
    numeric: NumericModel
    actions: Actions
    #: (n,) every configuration at t = 0: consistent (algebraic ones computed, periodic ones wrapped)
    #: when `started`; before, the differential ones as given and zeros (see `start`).
    y0: NDArray[np.float64] | None
    t_end: float
    #: Requested output times in (0, t_end] (sorted); None: every step the solver takes.
    times: NDArray[np.float64] | None
    #: Whether the output starts with the row at t = 0.
    with_start: bool
    method: str
    rtol: float
    atol: float
    #: RK4's fixed step (the output step), else None.
    step: float | None
    #: The model's simulation cache (names, differential configurations, libraries).
    cache: ModelCache
    #: The configurations x0 gave by name (algebraic ones among them must agree with their equations).
    given: Mapping[str, float]
    #: Whether y0 is consistent (`start` done); the native engine computes it in C otherwise.
    started: bool = False
    #: What a value leaving its limits does: "stop", "warn" or "ignore" (`limits`).
    on_limit: str = "stop"
    #: The values the run watches (`limits.watched`; () with "ignore"), found once per template.
    limits: tuple = ()
    #: Requested times from an adaptive method's interpolant (True) or by landing a step on each (False).
    dense: bool = True

    def at(self, x0: Mapping[str, float] | Sequence[float]) -> SimulationInputs:
        """This problem (a `template`) starting at x0: the differential configurations by name or
        in order, algebraic ones optional (SimulationError naming what is missing or unknown)."""
        y0, given = _raw_start(self.model, x0, self.cache)
        return SimulationInputs(
            self.model, self.numeric, self.actions, y0, self.t_end, self.times, self.with_start, self.method,
            self.rtol, self.atol, self.step, self.cache, given, False, self.on_limit, self.limits, self.dense,
        )  # fmt: skip

    @property
    def gives_algebraic(self) -> bool:
        return len(self.given) > len(self.cache.differential)

    def start(self) -> SimulationInputs:
        """This problem with y0 consistent and checked (SimulationError for a given algebraic value
        that disagrees, or one that cannot be computed)."""
        if self.started:
            return self
        scalar = self.scalar()
        y = self.y0.tolist()
        acts = self.actions
        u0 = acts.values(acts.segment_at(0.0), 0.0, y, self.numeric.params, scalar.project)
        projected = scalar.project(y, u0) if self.cache.projects else y
        check_start(self, projected)
        for limit in self.limits:
            value = limit.value(projected, u0)
            if not limit.inside(value):
                raise limits.refuse_start(self, limit, value)
        import numpy as np

        # (the constructor, not dataclasses.replace: a third of this method's time on every call)
        return SimulationInputs(
            self.model, self.numeric, self.actions, np.array(projected, dtype=float), self.t_end, self.times,
            self.with_start, self.method, self.rtol, self.atol, self.step, self.cache, self.given, True,
            self.on_limit, self.limits, self.dense,
        )  # fmt: skip

    @property
    def config_names(self) -> tuple[str, ...]:
        return self.cache.config_names

    @property
    def differential(self) -> tuple[int, ...]:
        return self.cache.differential

    def scalar(self) -> Scalar:
        return Scalar(self.model, self.numeric)

    def state(self, y) -> dict[str, float]:
        return {name: float(v) for name, v in zip(self.config_names, y, strict=True)}


class Scalar:
    """The model's generated Python class on one state at a time (lists of floats): faster than the
    NumPy batch functions for a single state, and the same formulas."""

    def __init__(self, model: Model, numeric: NumericModel) -> None:
        from ..numeric.compiled import PYTHON_CLASS

        self.generated = facts.get(model, PYTHON_CLASS)(numeric.params)

    def project(self, y, u) -> list[float]:
        self.generated.set_action(u)
        return self.generated.project(y)

    def f(self, y, u) -> list[float]:
        self.generated.set_action(u)
        return self.generated.rhs(0.0, y)


def numeric_model(model: Model, params: Mapping[str, float] | Sequence[float] | None) -> NumericModel:
    """`dcml.numeric.compile` (kept per model and parameters), its errors as SimulationError."""
    cache = model_cache(model)
    return _compiled(model, lambda: cache.numeric(model, params))


def template(
    model: Model,
    actions: Actions | ActionSpec,
    t_end: float,
    *,
    params: Mapping[str, float] | Sequence[float] | None,
    method: str,
    rtol: float,
    atol: float,
    outputs: float | Sequence[float] | None,
    on_limit: str = "stop",
    dense: bool = True,
) -> SimulationInputs:
    """Every input but the start checked: a problem without y0 (`SimulationInputs.at` gives it one), which
    `simulate` keeps for calls that change only the start."""
    on_limit = limits.check_policy(on_limit)
    if dense.__class__ is not bool:
        raise SimulationError(f"dense={dense!r}: give True (interpolate the output times) or False (land on each)")
    numeric, acts = _numeric_and_actions(model, params, actions)
    watched = () if on_limit == "ignore" else limits.watched(model, acts)
    if on_limit != "ignore":
        limits.check_constants(model, acts)
    cache = of(model)
    t_end = _positive(t_end, "t_end")
    if t_end > MAX_T_END:
        raise SimulationError(f"t_end={t_end:g} is later than {MAX_T_END:g} s (31 years): simulate a shorter time")
    if not (isinstance(rtol, int | float) and 0 < rtol < 1):
        raise SimulationError(f"rtol={rtol!r} is out of range: give a relative tolerance in (0, 1), e.g. 1e-8")
    if not (isinstance(atol, int | float) and 0 < atol < math.inf):
        raise SimulationError(f"atol={atol!r} is out of range: give an absolute tolerance > 0, e.g. 1e-10")
    method = "RK45" if method == "auto" else method
    if method not in methods.SIMULATE:
        hint = closest(str(method), methods.SIMULATE)
        raise SimulationError(
            f"unknown method `{method}`{f' (did you mean `{hint}`?)' if hint else ''}; choose one of"
            f" {', '.join(('auto', *methods.SIMULATE))}"
        )
    times, with_start, step = _outputs(outputs, t_end)
    if methods.BY_NAME[method].fixed:
        if not isinstance(outputs, int | float):
            raise SimulationError("RK4 takes a fixed step: give the output step as a number (outputs=0.01, --dt 0.01)")
        step = float(outputs)
    acts.switches(0.0, t_end)  # a schedule ending before t_end is an input error, found here
    return SimulationInputs(
        model, numeric, acts, None, t_end, times, with_start, method, float(rtol), float(atol), step, cache, {},
        False, on_limit, watched, dense,
    )  # fmt: skip


def _numeric_and_actions(
    model: Model, params: Mapping[str, float] | Sequence[float] | None, actions: Actions | ActionSpec
) -> tuple[NumericModel, Actions]:
    """(the compiled model, the checked actions), kept per model, parameters and actions."""
    cache = model_cache(model)
    return _compiled(model, lambda: cache.numeric_and_actions(model, params, actions))


def _compiled(model: Model, compile_: Callable[[], T]) -> T:
    """`compile_()`, its ValueError (a missing or unknown parameter) and GenerationError (code the
    generator refuses) as SimulationError."""
    from ..codegen import GenerationError

    try:
        return compile_()
    except ValueError as error:
        raise _parameter_error(error) from None
    except GenerationError as error:
        raise not_generated(model, error) from None


def not_generated(model: Model, error: Exception) -> SimulationError:
    """The error for a model that checks clean but whose code cannot be generated (the generator
    found, say, a division by zero once the equations are substituted into each other)."""
    reason = str(error).removeprefix(f"model `{model.name}`: ")
    return SimulationError(f"model `{model.name}` cannot be simulated: {reason}; `dcml generate` on it shows where")


def model_cache(model: Model) -> ModelCache:
    if not isinstance(model, Model):
        raise SimulationError(f"expected a checked model (dcml.load(path).model(name)), got {type(model).__name__}")
    return of(model)


def _parameter_error(error: ValueError) -> SimulationError:
    """`dcml.numeric.compile`'s ValueError (a missing or unknown parameter, one outside its limits)
    as SimulationError."""
    binding = getattr(error, "binding", None)
    if binding is not None and binding.reason in ("limits", "number"):
        return SimulationError(str(error))
    return SimulationError(f"{error}: give it with params={{name: value}} (or -p NAME=VALUE)")


def _positive(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SimulationError(f"{name}={value!r} must be a finite number")
    if value <= 0:
        raise SimulationError(f"{name}={value!r} must be > 0")
    return float(value)


def _outputs(outputs: float | Sequence[float] | None, t_end: float):
    import numpy as np

    if outputs is None:
        return None, True, None
    if isinstance(outputs, int | float) and not isinstance(outputs, bool):
        step = _positive(outputs, "the output step")
        count = math.floor(min(t_end / step, 2.0 * MAX_OUTPUTS) * (1 + 1e-12))
        if count > MAX_OUTPUTS:
            raise SimulationError(
                f"the output step {step:g} gives {t_end / step:.3g} outputs up to t_end={t_end:g}, more than"
                f" {MAX_OUTPUTS:,}: take a larger step (or give the times you need)"
            )
        times = np.arange(1, count + 2, dtype=float) * step  # k * step, one past the last
        if count and times[count - 1] >= t_end * (1 - 1e-12):
            times = times[:count]
        else:
            times[count] = t_end
        times[-1] = min(times[-1], t_end)
        return times, True, step
    try:
        times = np.array([float(v) for v in outputs], dtype=float)
    except (TypeError, ValueError):
        raise SimulationError("outputs must be None, an output step, or a sequence of times") from None
    if times.size == 0:
        raise SimulationError("outputs is an empty list of times: give at least one time, or an output step")
    if times.size > MAX_OUTPUTS:
        raise SimulationError(f"outputs lists {times.size:,} times, more than {MAX_OUTPUTS:,}: give fewer")
    if not np.all(np.isfinite(times)) or times.min() < 0 or times.max() > t_end:
        raise SimulationError(f"every output time must lie in [0, t_end={t_end:g}]")
    if np.any(np.diff(times) <= 0):
        raise SimulationError("output times must be increasing")
    with_start = bool(times[0] == 0.0)
    return times[times > 0], with_start, None


def _raw_start(model: Model, x0, cache: ModelCache):
    """(y: the differential configurations as given, zeros for the algebraic ones; the values
    given, by name), or SimulationError naming what is missing or unknown."""
    import numpy as np

    names = cache.config_names
    differential = cache.differential_names
    if x0.__class__ is dict or isinstance(x0, Mapping):
        given: dict[str, float] = {}
        known = cache.config_index
        for name, value in x0.items():
            if name not in known:  # the core binder's words ("`v` is an action of M, not a configuration")
                raise _unknown_start(model, str(name))
            if value.__class__ is not float or not isfinite(value):  # the common case without a message
                value = _finite(value, f"x0: `{name}`")
            given[name] = value
        if not given.keys() >= cache.differential_set:  # the core binder's rule and words
            try:
                binder.start(model, given)
            except binder.ValuesError as error:
                raise SimulationError(f"x0: {error}") from None
    else:
        if isinstance(x0, str | bytes) or not hasattr(x0, "__iter__"):
            raise SimulationError(
                f"x0 must map configuration names to numbers, or list the differential configurations in order"
                f" ({', '.join(differential)}); got {x0!r}"
            )
        values = list(x0)
        if len(values) != len(differential):
            raise SimulationError(
                f"x0 has {len(values)} values, but model `{model.name}` has {len(differential)} differential"
                f" configurations ({', '.join(differential)}): give them in that order, or by name"
            )
        given = {n: _finite(v, f"x0: `{n}`") for n, v in zip(differential, values, strict=True)}
    y = [0.0] * len(names)
    for i, name in zip(cache.differential, differential, strict=True):
        y[i] = given[name]
    return np.array(y), given


def _unknown_start(model: Model, name: str) -> SimulationError:
    """x0 names what is no configuration: the core binder's words, its fix in `simulate`'s arguments."""
    error = binder.unknown(model, name, "configuration")
    fix = {"action": "give it in actions", "parameter": "give it in params"}.get(error.actually or "", error.fix)
    return SimulationError(f"x0: {error.problem}; {fix}")


def check_start(problem: SimulationInputs, projected) -> None:
    """The consistent start (`projected`, every configuration) agrees with the algebraic values x0
    gave and is finite; SimulationError otherwise."""
    names = problem.config_names
    state = dict(zip(names, map(float, projected), strict=True))
    if problem.gives_algebraic:
        for i in problem.cache.algebraic:
            name = names[i]
            if name not in problem.given:
                continue
            try:  # the core binder's rule and words, as a scenario's
                binder.check_agreement(problem.model, name, problem.given[name], float(projected[i]))
            except binder.ValuesError as error:
                raise SimulationError(f"x0: {error}", equation=name, time=0.0, state=state) from None
    bad = [name for name, value in state.items() if not math.isfinite(value)]
    if bad:
        raise SimulationError(
            f"the initial state is singular: `{bad[0]}` cannot be computed ({describe_state(state)})",
            equation=bad[0],
            time=0.0,
            state=state,
        )


def _finite(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SimulationError(f"{where} must be a finite number, not {value!r}")
    try:
        number = float(value)
    except OverflowError:  # an int beyond any float (its digits may be too many even to print)
        raise SimulationError(f"{where} must be a finite number, not an integer beyond a float's range") from None
    if not math.isfinite(number):
        raise SimulationError(f"{where} must be a finite number, not {value!r}")
    return number


def actions_at(problem: SimulationInputs, t: float, y, scalar: Scalar | None = None) -> list[float]:
    """The actions at time t in raw state y (each stage of expressions reading the state projected
    with the actions known before it)."""
    acts = problem.actions
    project = (scalar or problem.scalar()).project
    return acts.values(acts.segment_at(t), t, y, problem.numeric.params, project)


@dataclass
class RawRun:
    """What an engine returns: output times and raw states (every configuration, the differential
    entries as integrated), accepted steps and evaluations of f."""

    t: NDArray[np.float64]  # (k,)
    y: NDArray[np.float64]  # (k, n)
    steps: int
    nfev: int
    #: The actions at each output, with y already projected with them (the native engine); None:
    #: computed from t and y afterwards.
    u: NDArray[np.float64] | None = None  # (k, m)
