"""What the simulation layer keeps per model, so that a second `simulate` or `propagate` of the same
model does only the work its own inputs need: the compiled model for each set of parameter values,
the checked actions for each action specification, the native library for each set of action
expressions, and facts of the model itself (which configurations are integrated, which algebraic
configurations read which actions).

It is one of the model's stages in `dcml.language.facts` ("simulation"): kept by model text in the
process's one cache, shared by every caller (the CLI, the language server's commands, the
planners), dropped with the model's other stages. A `ModelCache` is thread-safe: its lookups take
a lock; a library build takes another, so two threads asking for one library wait for one build.
"""

from __future__ import annotations

import math
import threading
from array import array
from collections import OrderedDict
from collections.abc import Callable, Hashable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Final, Generic, TypeVar

from ..language import facts
from ..language.model import Model
from . import exprs

if TYPE_CHECKING:
    from ..numeric import NumericModel
    from .actions import Actions, ActionSpec

T = TypeVar("T")

#: How many parameter sets, action specifications and bound native inputs each model keeps.
KEEP = 32


class _Lru(Generic[T]):
    """A small least-recently-used map (the caller holds the lock)."""

    def __init__(self, size: int = KEEP) -> None:
        self.size = size
        self.items: OrderedDict[Hashable, T] = OrderedDict()

    def get(self, key: Hashable) -> T | None:
        value = self.items.get(key)
        if value is not None:
            self.items.move_to_end(key)
        return value

    def put(self, key: Hashable, value: T) -> T:
        self.items[key] = value
        self.items.move_to_end(key)
        while len(self.items) > self.size:
            self.items.popitem(last=False)
        return value


class ModelCache:
    """The simulation layer's facts and caches for one model text (see the module docstring)."""

    def __init__(self, model: Model) -> None:
        configs = model.configs
        self.config_names: tuple[str, ...] = tuple(c.name for c in configs)
        self.action_names: tuple[str, ...] = tuple(a.name for a in model.actions)
        self.algebraic: tuple[int, ...] = tuple(i for i, c in enumerate(configs) if model.is_algebraic(c.name))
        algebraic = self.algebraic_set = frozenset(self.algebraic)
        self.config_index: dict[str, int] = {name: i for i, name in enumerate(self.config_names)}
        #: The integrated configurations (the others are computed by `project`).
        self.differential: tuple[int, ...] = tuple(i for i in range(len(configs)) if i not in algebraic)
        self.differential_names: tuple[str, ...] = tuple(self.config_names[i] for i in self.differential)
        self.differential_set: frozenset[str] = frozenset(self.differential_names)
        #: Whether `project` changes anything: an algebraic configuration or a periodic one.
        self.projects: bool = bool(self.algebraic) or any(c.periodic for c in configs)
        self.action_reads: dict[str, frozenset[str]] = _action_reads(model)
        self._lock = threading.Lock()
        self.build_lock = threading.Lock()
        self._numeric: _Lru[NumericModel] = _Lru()
        self._actions: _Lru[Actions] = _Lru()
        self._bound: _Lru[Any] = _Lru()  # whatever a caller derives (`bound`): really any value
        #: (differential, actions' C, compiler command) -> the hash naming the native library
        self.libraries: dict[tuple, str] = {}

    def numeric(self, model: Model, params: Mapping[str, float] | Sequence[float] | None) -> NumericModel:
        """`dcml.numeric.compile(model, params)`, kept per parameter values (ValueError as it raises)."""
        from .. import numeric

        return self._kept(self._numeric, _key(params), lambda: numeric.compile(model, params))

    def actions(self, model: Model, spec: Actions | ActionSpec) -> Actions:
        """`Actions.parse(model, spec)`, kept per specification (SimulationError as it raises)."""
        from .actions import Actions

        if isinstance(spec, Actions):
            return Actions.parse(model, spec)
        return self._kept(self._actions, _key(spec), lambda: Actions.parse(model, spec))

    def numeric_and_actions(
        self, model: Model, params: Mapping[str, float] | Sequence[float] | None, spec: Actions | ActionSpec
    ) -> tuple[NumericModel, Actions]:
        """(`numeric(model, params)`, `actions(model, spec)`) with one look-up when both are known."""
        key = (_key(params), _key(spec))
        if NO_KEY in key:
            return self.numeric(model, params), self.actions(model, spec)
        return self.bound(key, lambda: (self.numeric(model, params), self.actions(model, spec)))

    def bound(self, key: Hashable, make: Callable[[], T], valid: Callable[[T], bool] | None = None) -> T:
        """A value derived from inputs that `key` identifies (e.g. a simulation's checked inputs but
        its start), made once; made again when `valid` says a kept one is stale."""
        return self._kept(self._bound, key, make, valid)

    def _kept(self, kept: _Lru[T], key: Hashable, make: Callable[[], T], valid: Callable[[T], bool] | None = None) -> T:
        """`make()`, kept in `kept` under `key` (made again each time when the key is NO_KEY)."""
        if key is NO_KEY:
            return make()
        with self._lock:
            found = kept.get(key)
        if found is None or (valid is not None and not valid(found)):
            found = make()
            with self._lock:
                kept.put(key, found)
        return found


SIMULATION = facts.register("simulation", ModelCache)


def of(model: Model) -> ModelCache:
    """The model's cache (one per model text in the process)."""
    return facts.get(model, SIMULATION)


def action_reads(model: Model) -> dict[str, frozenset[str]]:
    """For each algebraic configuration, the actions its equation reads (through variables and
    other algebraic configurations too)."""
    return of(model).action_reads


def _action_reads(model: Model) -> dict[str, frozenset[str]]:
    actions = {a.name for a in model.actions}
    memo: dict[str, frozenset[str]] = {}

    def reads(name: str, path: frozenset[str]) -> frozenset[str]:
        if name in actions:
            return frozenset((name,))
        equation = model.equation_for.get(name)
        if equation is None or equation.derivative or equation.expr is None or name in path:
            return frozenset()  # a parameter, a constant, a differential configuration (or a cycle: an error)
        if name not in memo:
            try:
                used = exprs.names(equation.expr)
            except exprs.ExpressionError:
                used = []
            memo[name] = frozenset().union(*(reads(n, path | {name}) for n in used))
        return memo[name]

    return {c.name: reads(c.name, frozenset()) for c in model.algebraic_configs}


#: What `_key` gives for an input it cannot stand in for.
NO_KEY: Final = object()


def key_of(*values: Any) -> Hashable:
    """A hashable stand-in for several inputs together (see `_key`); NO_KEY when one has none."""
    parts = tuple(map(_key, values))
    return NO_KEY if NO_KEY in parts else parts


def _key(value: Any) -> Hashable:
    """A hashable stand-in for parameters or an action specification, equal only for inputs that
    give the same result (so a value's type is part of it: True is not 1); NO_KEY when there is
    none (the caller then computes without keeping the result)."""
    kind = value.__class__
    if kind is float:  # the common cases first, without the checks below
        if value == value and value != 0.0:  # not NaN (no key), not ±0.0 (signed)
            return (kind, value)
    elif kind is str or kind is int or value is None:
        return (kind, value)
    elif kind is dict:  # names to numbers or text
        parts = []
        for name, item in value.items():
            kind = item.__class__
            if (kind is float and item == item and item != 0.0) or kind is int or kind is str:
                parts.append((name, kind, item))
            else:  # ±0.0, NaN, another type: told apart below
                return _key_of_any(value)
        return ("dict", tuple(parts))
    return _key_of_any(value)


_FLOATS: Final = {float}
_TUPLES: Final = {tuple}


def _key_of_any(value: Any) -> Hashable:
    kind = value.__class__
    if kind is list or kind is tuple:
        kinds = set(map(type, value))
        if kinds == _FLOATS and value:  # output times: their bits at once (-0.0 is not 0.0)
            return ("floats", array("d", value).tobytes())
        if kinds == _TUPLES and all(len(item) == 2 for item in value):  # a schedule: (until, {name: value}), …
            parts = tuple((_key(until), _key(row)) for until, row in value)
            return NO_KEY if any(NO_KEY in part for part in parts) else ("pairs", parts)
    elif getattr(kind, "cache_key", None) is not None:  # an `Actions`: its key made once, with it
        return value.cache_key
    if value is None or isinstance(value, str):
        return (type(value), value)
    if isinstance(value, float):
        if math.isnan(value):
            return NO_KEY
        return (type(value), value, math.copysign(1.0, value))  # -0.0 is not 0.0 either
    if isinstance(value, int):
        return (type(value), value)
    if isinstance(value, Mapping):
        items = [(name, _key(item)) for name, item in value.items()]
        if any(inner is NO_KEY or not isinstance(name, str) for name, inner in items):
            return NO_KEY
        return ("mapping", tuple(items))
    if isinstance(value, Sequence) and not isinstance(value, bytes):
        parts = tuple(_key(item) for item in value)
        return NO_KEY if any(inner is NO_KEY for inner in parts) else ("sequence", parts)
    kind = getattr(getattr(value, "dtype", None), "kind", None)
    if kind is not None and kind in "fiu" and hasattr(value, "tobytes"):  # a NumPy array of numbers
        return ("array", value.dtype.str, value.shape, value.tobytes())  # its bits: -0.0 is not 0.0
    return NO_KEY


__all__ = ["KEEP", "NO_KEY", "SIMULATION", "ModelCache", "action_reads", "key_of", "of"]
