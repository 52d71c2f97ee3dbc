"""Actions over time: constants by name, a piecewise-constant schedule, or DCML expressions of `t`,
the configurations and the parameters (a simple feedback law).

    Actions.parse(model, {"u_l": 2.0, "u_r": "2 + 0.5 * sin(t)"})
    Actions.parse(model, [(5.0, {"u_l": 1, "u_r": 2}), (10.0, {"u_l": 2, "u_r": 1})])

A schedule is a list of `(until_t, values)`: each segment holds from the previous one's end (the
start for the first) up to `until_t`; the last may say `math.inf`. Every segment names every
action. The integrators restart at each switch, so a jump in an action is never smoothed over.
Expressions see the configurations as a trajectory reports them (algebraic ones computed,
periodic ones wrapped into their range) and the parameters by name. An algebraic configuration
whose equation reads an action is computed with that action's value: the expressions of a segment
are evaluated in stages (`Segment.stages`), each after the actions it needs through the algebraic
configurations it reads; a law that needs itself that way (an algebraic loop) is refused.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import NoReturn

from ..language.builtins import CONSTANTS
from ..language.model import Model
from ..language.suggest import closest
from ..language.syntax import Expr
from . import exprs
from .simulation_error import SimulationError

ActionSpec = Mapping[str, "float | str"] | Sequence[tuple[float, Mapping[str, "float | str"]]]


@dataclass(frozen=True)
class Expression:
    """An action given as a DCML expression."""

    text: str
    tree: Expr
    reads_state: bool  # reads a configuration (the state must be projected before evaluating it)


Value = float | Expression


#: One stage of a segment's expressions: (project the state first?, the actions it computes).
Stage = tuple[bool, tuple[int, ...]]


@dataclass(frozen=True)
class Segment:
    until: float
    values: tuple[Value, ...]  # in ACTION order
    #: The expressions in evaluation order (see the module docstring); () when all are constants.
    stages: tuple[Stage, ...] = ()

    @property
    def constant(self) -> bool:
        return not any(isinstance(v, Expression) for v in self.values)


@dataclass(frozen=True)
class Actions:
    """Validated actions for one model (build with `Actions.parse`)."""

    model_name: str
    names: tuple[str, ...]
    segments: tuple[Segment, ...]
    #: How an expression's names are read: name -> ("t",) | ("y", i) | ("p", j) | ("value", v).
    slots: Mapping[str, tuple]

    @classmethod
    def parse(cls, model: Model, spec: Actions | ActionSpec) -> Actions:
        """Validate `spec` against `model` (names, numbers, expressions); SimulationError says
        what is wrong and how to fix it."""
        if isinstance(spec, Actions):
            if spec.model_name != model.name or spec.names != tuple(a.name for a in model.actions):
                raise SimulationError(f"these actions were made for model `{spec.model_name}`, not `{model.name}`")
            return spec
        slots = _slots(model)
        names = tuple(a.name for a in model.actions)
        if isinstance(spec, Mapping):
            return cls(model.name, names, (_segment(model, math.inf, spec, slots, None),), slots)
        if isinstance(spec, str | bytes) or not isinstance(spec, Sequence):
            raise SimulationError(
                "actions must be a mapping {name: value or expression} or a schedule [(until_t, {name: value}), …]"
            )
        if not spec:
            raise SimulationError("the action schedule is empty: give at least one (until_t, {name: value}) segment")
        segments, previous = [], -math.inf
        for number, item in enumerate(spec, 1):
            if not (isinstance(item, Sequence) and len(item) == 2 and isinstance(item[1], Mapping)):
                raise SimulationError(f"schedule segment {number}: write it as (until_t, {{name: value}})")
            until = _number(item[0], f"schedule segment {number}: until_t")
            if math.isnan(until) or until <= previous:
                raise SimulationError(
                    f"schedule segment {number}: until_t={until:g} must be later than the segment before"
                    f" ({previous:g}); list the segments in time order"
                )
            previous = until
            segments.append(_segment(model, until, item[1], slots, number))
        return cls(model.name, names, tuple(segments), slots)

    @cached_property
    def cache_key(self) -> tuple:
        """A hashable stand-in for these actions, equal only for actions that simulate alike (their
        model's names, each segment's end and values: a number's bits, an expression's text, and how
        its names are read), made once per object: a caller passing one `Actions` to many
        `simulate` calls has its setup found in the model's cache without keying it again."""
        from .cache import key_of

        segments = tuple(
            (key_of(s.until), tuple(("expr", v.text) if isinstance(v, Expression) else key_of(v) for v in s.values))
            for s in self.segments
        )
        return ("Actions", self.model_name, self.names, segments, tuple(sorted(self.slots.items())))

    @property
    def reads_state(self) -> bool:
        return any(isinstance(v, Expression) and v.reads_state for s in self.segments for v in s.values)

    def switches(self, t0: float, t_end: float) -> list[tuple[float, float, int]]:
        """(start, end, segment index) of each piece of [t0, t_end]; SimulationError when the
        schedule ends before t_end."""
        pieces, start = [], t0
        for index, segment in enumerate(self.segments):
            if segment.until <= start:
                continue
            end = min(segment.until, t_end)
            pieces.append((start, end, index))
            start = end
            if end >= t_end:
                return pieces
        last = self.segments[-1].until
        raise SimulationError(
            f"the action schedule ends at t={last:g}, before t_end={t_end:g}: extend its last segment's until_t"
            " (or write inf)"
        )

    def segment_at(self, t: float) -> int:
        for index, segment in enumerate(self.segments):
            if t < segment.until:
                return index
        return len(self.segments) - 1

    @cached_property
    def _evaluators(self) -> tuple[tuple[exprs.Evaluator, ...], ...]:
        resolve = self.slots.__getitem__
        out = []
        for segment in self.segments:
            row = []
            for value in segment.values:
                if isinstance(value, Expression):
                    row.append(exprs.evaluator(value.tree, resolve))
                else:
                    row.append(lambda t, y, p, v=value: v)
            out.append(tuple(row))
        return tuple(out)

    def evaluators(self) -> tuple[tuple[exprs.Evaluator, ...], ...]:
        """For each segment, each action's function (t, y, p) -> float (constants included; built
        once per Actions)."""
        return self._evaluators

    def values(self, segment: int, t: float, y, p, project: Callable[[object, list[float]], object]) -> list[float]:
        """Every action of `segment` at time t in raw state y: the constants, then each stage of
        expressions, a stage that reads the state seeing `project(y, u)` with the actions known so
        far (NaN where one is still to come: no expression of the stage reads those)."""
        u = list(self.constant_rows[segment])
        functions = self._evaluators[segment]
        for needs_state, indices in self.segments[segment].stages:
            state = project(y, u) if needs_state else y
            for i in indices:
                u[i] = functions[i](t, state, p)
        return u

    @cached_property
    def constant_rows(self) -> tuple[tuple[float, ...], ...]:
        """Each segment's values, NaN where an action is an expression (the native engine's table)."""
        return tuple(tuple(v if isinstance(v, float) else math.nan for v in s.values) for s in self.segments)

    def constants(self) -> list[list[float]]:
        """`constant_rows` as lists."""
        return [list(row) for row in self.constant_rows]

    def c_source(self) -> str:
        """`dcml_actions(seg, t, y, p, u)`: writes each expression action of segment `seg` into u,
        which holds the segment's constants (and NaN for the expressions) on entry, stage by stage
        (a stage reading the state sees `y` projected with the actions known so far)."""
        return self._c_source

    @cached_property
    def _c_source(self) -> str:
        resolve = self.slots.__getitem__
        cases = []
        for index, segment in enumerate(self.segments):
            lines = []
            for needs_state, indices in segment.stages:
                if needs_state:
                    lines.append("        memcpy(ys, y_raw, sizeof ys);\n        PROJECT(ys, u, p);")
                source = "ys" if needs_state else "y_raw"
                for i in indices:
                    value = segment.values[i]
                    assert isinstance(value, Expression)
                    c_text = exprs.to_c(value.tree, resolve)
                    lines.append(f"        {{ const double *y = {source}; u[{i}] = {c_text}; }}")
            if lines:
                cases.append(f"    case {index}:\n" + "\n".join(lines) + "\n        break;")
        body = "\n".join(cases)
        return (
            exprs.C_HELPERS
            + "static void dcml_actions(int seg, double t, const double *y_raw, const double *p, double *u)\n{\n"
            + "    double ys[NX];\n    (void)t; (void)y_raw; (void)p; (void)u; (void)ys;\n"
            + (f"    switch (seg) {{\n{body}\n    default:\n        break;\n    }}\n" if cases else "    (void)seg;\n")
            + "}\n"
        )

    def describe(self) -> str:
        """One line for a summary."""

        def text(v: Value) -> str:
            return v.text if isinstance(v, Expression) else f"{v:g}"

        parts = []
        for segment in self.segments:
            values = ", ".join(f"{n}={text(v)}" for n, v in zip(self.names, segment.values, strict=True))
            parts.append(values if segment.until == math.inf else f"until t={segment.until:g}: {values}")
        return "; ".join(parts)


def _slots(model: Model) -> dict[str, tuple]:
    slots: dict[str, tuple] = {name: ("value", c.value) for name, c in CONSTANTS.items()}
    slots.update({c.name: ("value", c.value) for c in model.constants if c.value is not None})
    slots.update({p.name: ("p", j) for j, p in enumerate(model.params)})
    slots.update({c.name: ("y", i) for i, c in enumerate(model.configs)})
    slots.setdefault("t", ("t",))
    return slots


def _number(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SimulationError(f"{where} must be a number, not {value!r}")
    return float(value)


def _segment(model: Model, until: float, given: object, slots: Mapping[str, tuple], number: int | None) -> Segment:
    where = "actions" if number is None else f"schedule segment {number}"
    values = _values(model, given, slots, where)
    return Segment(until, values, _stages(model, values, where))


def _stages(model: Model, values: tuple[Value, ...], where: str) -> tuple[Stage, ...]:
    """The segment's expressions in stages: each stage's expressions read, through the algebraic
    configurations, only actions that are constants or computed by an earlier stage."""
    from .cache import action_reads

    reads = action_reads(model)
    names = [a.name for a in model.actions]
    known = {names[i] for i, v in enumerate(values) if not isinstance(v, Expression)}
    pending = [i for i, v in enumerate(values) if isinstance(v, Expression)]
    needs: dict[int, set[str]] = {}
    for i in pending:
        value = values[i]
        assert isinstance(value, Expression)
        needs[i] = set().union(*(reads.get(n, frozenset()) for n in exprs.names(value.tree)))
    stages: list[Stage] = []
    while pending:
        ready = tuple(i for i in pending if needs[i] <= known)
        if not ready:
            _loop(model, values, pending, reads, where)
        reads_state = any(values[i].reads_state for i in ready)  # type: ignore[union-attr]
        stages.append((reads_state, ready))
        known.update(names[i] for i in ready)
        pending = [i for i in pending if i not in ready]
    return tuple(stages)


def _loop(model: Model, values: tuple[Value, ...], pending: list[int], reads, where: str) -> NoReturn:
    """Raise the error for expressions that need each other through algebraic configurations."""
    names = [a.name for a in model.actions]
    waiting = {names[i] for i in pending}
    for i in pending:
        value = values[i]
        assert isinstance(value, Expression)
        for config in exprs.names(value.tree):
            needed = sorted(reads.get(config, frozenset()) & waiting)
            if needed:
                other = needed[0]
                turn = "" if other == names[i] else ", whose expression needs this one in turn"
                raise SimulationError(
                    f"{where}: `{names[i]}` = `{value.text}` reads `{config}`, whose equation reads the action"
                    f" `{other}`{turn}: an algebraic loop; write the law without `{config}`"
                )
    raise AssertionError("no stage is ready, so some expression reads an action still to come")


def _values(model: Model, given: Mapping[str, object], slots: Mapping[str, tuple], where: str):
    names = [a.name for a in model.actions]
    for name in given:
        if name not in names:
            hint = closest(str(name), names)
            suggestion = f" (did you mean `{hint}`?)" if hint else ""
            raise SimulationError(
                f"{where}: model `{model.name}` has no action `{name}`{suggestion}; its actions: {', '.join(names)}"
            )
    missing = [n for n in names if n not in given]
    if missing:
        raise SimulationError(f"{where}: give a value for {', '.join(f'`{n}`' for n in missing)}")
    values: list[Value] = []
    for name in names:
        value = given[name]
        if isinstance(value, str):
            values.append(_expression(model, name, value, slots, where))
        else:
            number = _number(value, f"{where}: `{name}`")
            if not math.isfinite(number):
                raise SimulationError(f"{where}: `{name}` = {number} is not a finite number")
            values.append(number)
    return tuple(values)


def _expression(model: Model, action: str, text: str, slots: Mapping[str, tuple], where: str) -> Expression:
    try:
        tree = exprs.parse(text)
        used = exprs.names(tree)
        exprs.check_calls(tree)
    except exprs.ExpressionError as error:
        raise SimulationError(f"{where}: `{action}` = {error}") from None
    for name in used:
        if name == "t" and name in model.symbols:
            raise SimulationError(
                f"{where}: `{action}` = `{text}`: `t` is both the time and a name of model `{model.name}`; rename it"
            )
        if name not in slots:
            readable = [n for n, s in slots.items() if s[0] in ("y", "p", "t")]
            hint = closest(name, readable)
            suggestion = f" (did you mean `{hint}`?)" if hint else ""
            raise SimulationError(
                f"{where}: `{action}` = `{text}` reads `{name}`{suggestion}, which is not the time `t`,"
                " a configuration, a parameter or a constant"
            )
    reads_state = any(slots[n][0] == "y" for n in used)
    return Expression(text, tree, reads_state)
