"""A model's values bound once, by one rule: parameters (by name or in PARAM order, the defaults
filling the others, within their limits), start configurations (names checked, every differential
one given, non-periodic ones within their limits: a periodic one wraps into its range, so any value
is a start) and actions (within their limits).

Every entry point binds through this module: the scenario reader, `dcml.numeric.compile` (and with
it `simulate` and `propagate`), the planner, `dcml analyze --at` and `dcml.analysis.linearize`. A
mistake is a `ValuesError` carrying the name, the problem and the fix; each entry point words it in
its own frame (a scenario's dotted key, a command-line option, a Python ValueError).

Pure Python on the language core.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Iterable, Mapping, Sequence

from .model import Model
from .suggest import closest

#: What a name of a model is, as the messages say it.
KINDS = ("parameter", "configuration", "action")
#: The fix for a value outside its limits (a start's says "start inside them").
INSIDE = "give a value inside them (or change the limits in the model)"
START = "start inside them (or change the limits in the model)"


class ValuesError(Exception):
    """A value the model refuses. `reason` says which rule: "unknown" (no such name; `actually` is
    the kind it has when it names something else), "missing", "limits", "number" (not a number),
    "count" (a sequence of the wrong length), "algebraic" (a computed configuration given where
    only differential ones are taken), "disagrees" (a given algebraic start its equation does not
    give)."""

    def __init__(
        self,
        kind: str,
        name: str,
        reason: str,
        problem: str,
        fix: str = "",
        *,
        actually: str | None = None,
        names: tuple[str, ...] = (),
    ) -> None:
        self.kind, self.name, self.reason, self.problem, self.fix = kind, name, reason, problem, fix
        self.actually = actually
        #: every name the rule found (several parameters without a default, say); `name` is the first
        self.names = names or (name,)
        super().__init__(f"{problem}; {fix}" if fix else problem)


def show(value: float) -> str:
    """A number as it is, the shortest text that reads back to the same double (`-0.8000001`, not
    `-0.8`; `2`, not `2.0`)."""
    value = float(value)
    if math.isfinite(value) and value == int(value) and abs(value) < 1e16:
        return str(int(value))
    return repr(value)


def interval(low: float, high: float) -> str:
    return f"[{show(low)}, {show(high)}]"


def inside(value: float, low: float, high: float) -> bool:
    """The rule of every limit: closed at both ends (NaN is outside any finite limit)."""
    return low <= value <= high


def kinds(model: Model) -> dict[str, str]:
    """Every name a model's values use, and what it is (for "`v` is an action, not a parameter")."""
    found = {c.name: "configuration" for c in model.configs}
    found.update({a.name: "action" for a in model.actions})
    found.update({p.name: "parameter" for p in model.params})
    return found


def _a(noun: str) -> str:
    return ("an " if noun[0] in "aeiou" else "a ") + noun


def names_of(model: Model, kind: str) -> list[str]:
    decls = {"parameter": model.params, "configuration": model.configs, "action": model.actions}[kind]
    return [d.name for d in decls]


def unknown(model: Model, name: str, kind: str, names: Sequence[str] | None = None) -> ValuesError:
    """The error for `name`, not one of the model's `kind`s (`names`: those it may be; default all)."""
    names = names_of(model, kind) if names is None else list(names)
    other = kinds(model).get(name)
    if other is not None and other != kind:
        return ValuesError(
            kind,
            name,
            "unknown",
            f"`{name}` is {_a(other)} of {model.name}, not {_a(kind)}",
            f"give it as {_a(other)}",
            actually=other,
        )
    listed = ", ".join(names) if names else "none"
    suggestion = closest(name, names)
    return ValuesError(
        kind,
        name,
        "unknown",
        f"unknown {kind} `{name}` of {model.name} (its {kind}s: {listed})",
        f"did you mean `{suggestion}`?" if suggestion else f"use one of {model.name}'s {kind}s",
    )


def check_names(model: Model, given: Iterable[str], kind: str, names: Sequence[str] | None = None) -> None:
    """Every name in `given` is one of the model's `kind`s (or of `names`)."""
    known = names_of(model, kind) if names is None else list(names)
    for name in given:
        if name not in known:
            raise unknown(model, name, kind, known)


def number(value: object, kind: str, name: str) -> float:
    """A value as a float: a real number (or its text); never a bool."""
    if not isinstance(value, bool):
        try:
            return float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            pass
    raise ValuesError(kind, name, "number", f"{kind} `{name}` must be a number, not {value!r}", "give a number")


def limit_error(kind: str, name: str, value: float, low: float, high: float, fix: str) -> ValuesError:
    of = f"the action `{name}`" if kind == "action" else f"`{name}`"
    return ValuesError(kind, name, "limits", f"{show(value)} is outside the limits {interval(low, high)} of {of}", fix)


# -- parameters -----------------------------------------------------------------------------------
def parameters(model: Model, given: Mapping[str, object] | Sequence[object] | None = None) -> dict[str, float]:
    """Every parameter's value, in PARAM order: `given` by name (the defaults fill the others) or as
    a sequence in PARAM order; each within its limits."""
    decls = model.params
    names = [p.name for p in decls]
    if given is None:
        given = {}
    if isinstance(given, Mapping):
        check_names(model, given, "parameter", names)
        missing = tuple(p.name for p in decls if p.name not in given and p.default_value is None)
        if missing:
            raise ValuesError(
                "parameter",
                missing[0],
                "missing",
                f"missing: {model.name}'s parameter `{missing[0]}` has no default",
                "give its value",
                names=missing,
            )
        values = {
            p.name: number(given[p.name], "parameter", p.name) if p.name in given else float(p.default_value)  # type: ignore[arg-type]
            for p in decls
        }
    else:
        if isinstance(given, str | bytes) or not hasattr(given, "__iter__"):
            raise ValuesError(
                "parameter",
                "",
                "count",
                f"parameters must map names to numbers, or list the values in PARAM order ({', '.join(names)});"
                f" got {given!r}",
            )
        listed = list(given)
        if len(listed) != len(names):
            raise ValuesError(
                "parameter",
                "",
                "count",
                f"model `{model.name}` has {len(names)} parameters ({', '.join(names)}), got {len(listed)}",
            )
        values = {n: number(v, "parameter", n) for n, v in zip(names, listed, strict=True)}
    for p in decls:
        limits = p.range
        if limits is not None and not inside(values[p.name], *limits):
            raise limit_error("parameter", p.name, values[p.name], *limits, INSIDE)
    return values


# -- start configurations -------------------------------------------------------------------------
def start(model: Model, given: Mapping[str, float]) -> tuple[dict[str, float], dict[str, float]]:
    """(every differential configuration's start, the algebraic ones `given` names): names checked,
    every differential one required. The limits are `check_start`'s (an algebraic start is computed
    first)."""
    check_names(model, given, "configuration")
    x0 = {}
    for c in model.differential_configs:
        if c.name not in given:
            algebraic = ", ".join(a.name for a in model.algebraic_configs)
            note = f" ({algebraic}: computed from them)" if algebraic else ""
            raise ValuesError(
                "configuration",
                c.name,
                "missing",
                f"missing: the start value of every differential configuration is needed{note}",
                f"give `{c.name}` a value",
            )
        x0[c.name] = given[c.name]
    return x0, {c.name: given[c.name] for c in model.algebraic_configs if c.name in given}


def check_start(model: Model, values: Mapping[str, float], computed: Collection[str] = ()) -> None:
    """Every configuration in `values` with limits starts inside them; a periodic one's range is
    where it wraps, not a limit. `computed`: the names whose value was computed (said so)."""
    for decl, (low, high) in zip(model.configs, model.config_bounds, strict=True):
        value = values.get(decl.name)
        if decl.periodic or value is None or inside(value, low, high):
            continue
        error = limit_error("configuration", decl.name, value, low, high, START)
        if decl.name in computed:
            error.problem = f"the computed {error.problem}"
            error.args = (f"{error.problem}; {error.fix}",)
        raise error


def check_agreement(model: Model, name: str, given: float, computed: float) -> None:
    """A given start of the algebraic configuration `name` agrees with the value its equation
    computes (`computed`): equal within 1e-9 of the computed value (at least 1e-9), a periodic one
    up to whole periods of its range (its range is its period: `spin periodic in [0, 1)` agrees
    with itself plus 1, not plus 2π). A computed value that is not finite agrees with nothing."""
    index = names_of(model, "configuration").index(name)
    low, high = model.config_bounds[index]
    difference = given - computed
    if model.configs[index].periodic and math.isfinite(difference):  # remainder refuses inf
        difference = math.remainder(difference, high - low)
    if math.isfinite(computed) and abs(difference) <= 1e-9 * max(1.0, abs(computed)):
        return
    raise ValuesError(
        "configuration",
        name,
        "disagrees",
        f"{show(given)} disagrees with {show(computed)}, the value {model.name}'s equation for `{name}` gives from"
        " the other configurations",
        f"leave `{name}` out (it is computed), or change the configurations it is computed from",
    )


# -- actions ----------------------------------------------------------------------------------------
def check_action(model: Model, name: str, value: float | str) -> float | str:
    """A constant action's value within its limits (an expression, a string, is checked as it runs)."""
    index = names_of(model, "action").index(name)
    low, high = model.action_bounds[index]
    if isinstance(value, float | int) and not isinstance(value, bool) and not inside(value, low, high):
        raise limit_error("action", name, value, low, high, INSIDE)
    return value


# -- a point: configurations, actions and parameters by name --------------------------------------
def point(model: Model, given: Mapping[str, float]) -> dict[str, float]:
    """Every differential configuration, action and parameter at a point named by `given` (any of
    the three; configurations and actions not given are 0, parameters their defaults), each value
    within its limits (a periodic configuration wraps: any value is in its range)."""
    known = kinds(model)
    for name in given:
        kind = known.get(name)
        if kind is None:
            everything = list(known)
            suggestion = closest(name, everything)
            raise ValuesError(
                "value",
                name,
                "unknown",
                f"`{name}` is not a configuration, action or parameter of `{model.name}`",
                f"did you mean `{suggestion}`?" if suggestion else f"use one of {', '.join(everything)}",
            )
        if kind == "configuration" and model.is_algebraic(name):
            states = ", ".join(c.name for c in model.differential_configs)
            raise ValuesError(
                kind,
                name,
                "algebraic",
                f"`{name}` is algebraic (a function of {states})",
                "give the differential configurations instead",
            )
    fix = INSIDE
    bounds = dict(zip((c.name for c in model.configs), model.config_bounds, strict=True))
    for c in model.differential_configs:  # only those given: a configuration not given is 0
        if c.name in given and not c.periodic and not inside(float(given[c.name]), *bounds[c.name]):
            raise limit_error("configuration", c.name, float(given[c.name]), *bounds[c.name], fix)
    for name in names_of(model, "action"):
        if name in given:
            check_action(model, name, float(given[name]))
    configs = {c.name: float(given.get(c.name, 0.0)) for c in model.differential_configs}
    actions = {a.name: float(given.get(a.name, 0.0)) for a in model.actions}
    params = parameters(model, {p.name: given[p.name] for p in model.params if p.name in given})
    return {**configs, **actions, **params}
