"""`analyze_control(model)`: what kind of control system a model is.

Over the differential configurations x (the algebraic ones are functions of them, so they add no
dimension): the control-affine split f = f0(x) + G(x)·u, drift, the generic rank of G and of its
Lie-bracket closure depth by depth, the verdict, and the Pfaffian constraints. The verdicts:

- driftless, closure rank n: **controllable** (Chow–Rashevskii); "fully actuated" when G alone has
  rank n (every direction actuated, no constraint), "nonholonomic" when brackets were needed;
- driftless, closure rank = rank G < n: **holonomic** (G involutive: by Frobenius, the reachable set
  from a point is a submanifold of dimension rank G);
- driftless, rank G < closure rank < n: **nonholonomic**, not controllable (reachable set: a
  submanifold of the closure's dimension);
- with drift: the accessibility rank ({f0, G} and their brackets): **accessible** when it is n,
  **not accessible** otherwise; small-time local controllability is not decided;
- f not affine in u: **not control-affine**, naming the equation and the action;
- **unknown** when the deadline (or `depth`) stopped the closure before anything was decided.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field
from typing import Any

import sympy

from ..language import facts
from ..language.model import Model
from ..symbolic import stages as symbolic_stages
from ..symbolic import system
from ..symbolic.system import deep_recursion
from . import affine, constraints
from .brackets import Field, closure
from .deadline import Deadline
from .sampling import DIGITS, RELATIVE_TOLERANCE, AnalysisError, Sampler, symbol

#: The options of the cached stage "analysed" (what the server and the CLI share).
DEFAULT_DEADLINE = 5.0
SCHEMA = 1


@dataclass(frozen=True)
class ControlAnalysis:
    """The result, as plain data (`to_json` gives the documented, stable form)."""

    model: str
    states: tuple[str, ...]
    actions: tuple[str, ...]
    algebraic: tuple[str, ...]
    affine: bool
    not_affine: str | None
    drift: bool | None
    fields: tuple[str, ...]
    ranks: tuple[int, ...]
    raised_by: tuple[tuple[int, str], ...]
    verdict: str
    properties: tuple[str, ...]
    summary: str
    constraints: tuple[str, ...]
    notes: tuple[str, ...]
    complete: bool
    stopped: str | None
    depth: int | None = field(default=None)

    def to_json(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA,
            "model": self.model,
            "dimensions": {"states": len(self.states), "actions": len(self.actions), "algebraic": len(self.algebraic)},
            "states": list(self.states),
            "algebraic": list(self.algebraic),
            "actions": list(self.actions),
            "affine": self.affine,
            "not_affine": self.not_affine,
            "drift": self.drift,
            "fields": list(self.fields),
            "ranks": list(self.ranks),
            "brackets": [{"depth": d, "bracket": b} for d, b in self.raised_by],
            "verdict": self.verdict,
            "properties": list(self.properties),
            "summary": self.summary,
            "constraints": list(self.constraints),
            "notes": list(self.notes),
            "complete": self.complete,
            "stopped": self.stopped,
        }


def analyze_control(model: Model, *, depth: int | None = None, deadline: float = DEFAULT_DEADLINE) -> ControlAnalysis:
    """The control analysis of a checked model without errors (`SymbolicError` otherwise). With the
    default options it is the facts stage "analysed": computed once per model text. `depth`: the
    deepest Lie brackets (None: until the rank settles); `deadline`: seconds (> 0, inf: none)."""
    if depth is not None and (isinstance(depth, bool) or not isinstance(depth, int) or depth < 0):
        raise AnalysisError(f"depth={depth!r:.40} must be a whole number >= 0 (or None: until the rank settles)")
    if isinstance(deadline, bool) or not isinstance(deadline, numbers.Real) or not deadline > 0:
        raise AnalysisError(f"deadline={deadline!r:.40} must be a number of seconds > 0 (inf: no deadline)")
    if depth is None and deadline == DEFAULT_DEADLINE and model.text:
        return facts.get(model, ANALYSED)
    return _analyze(model, depth, deadline)


def rates(model: Model) -> list[tuple[str, sympy.Expr]]:
    """f over the differential configurations: the "lowered" stage's if it is ready, else f alone
    (the lowering without its Jacobians, much cheaper for a large model)."""
    lowered = facts.peek(model, symbolic_stages.LOWERED)
    f = lowered.rhs.exprs if lowered is not facts.PENDING else system.rates(model)
    return [(c.name, e) for c, e in zip(model.configs, f, strict=True) if not model.is_algebraic(c.name)]


def _analyze(model: Model, depth: int | None, seconds: float) -> ControlAnalysis:
    clock = Deadline(seconds)
    with deep_recursion():
        return _Analysis(model, depth, clock).run()


class _Analysis:
    def __init__(self, model: Model, depth: int | None, deadline: Deadline) -> None:
        self.model = model
        self.depth = depth
        self.deadline = deadline
        self.states = tuple(c.name for c in model.differential_configs)
        self.actions = tuple(a.name for a in model.actions)
        self.algebraic = tuple(c.name for c in model.algebraic_configs)

    def where(self) -> str:
        """The note every output carries: over which configurations the analysis is."""
        listed = ", ".join(self.states) or "none"
        if not self.algebraic:
            return f"over the configurations {listed} (none is algebraic)"
        return (
            f"over the differential configurations {listed}; {', '.join(self.algebraic)} "
            f"{'is' if len(self.algebraic) == 1 else 'are'} algebraic: functions of the differential ones"
        )

    def result(self, **values: Any) -> ControlAnalysis:
        base = {
            "model": self.model.name,
            "states": self.states,
            "actions": self.actions,
            "algebraic": self.algebraic,
            "depth": self.depth,
        }
        return ControlAnalysis(**base, **values)

    def run(self) -> ControlAnalysis:
        rows = rates(self.model)
        us = [symbol(a) for a in self.actions]
        xs = [symbol(s) for s in self.states]
        sampler = Sampler(self.model)
        split = affine.split(rows, us, sampler.points)
        if not split.affine:
            return self.not_affine(split)
        n = len(xs)
        has_drift = any(e != 0 for e in split.drift)
        generators = [Field("f0", split.drift, 0)] if has_drift else []
        generators += [Field(f"g_{a}", c, 0) for a, c in zip(self.actions, split.columns, strict=True)]
        found = closure(generators, xs, sampler, self.deadline, self.depth)
        rank_g = sampler.rank([(id(c), c) for c in split.columns])
        notes = [self.where(), _sampling_note(sampler)]
        texts, simplified = [], True
        if self.deadline.expired():
            notes.append(f"constraints not computed ({self.deadline.describe()})")
        else:
            texts, simplified = constraints.pfaffian(
                list(self.states), list(split.columns), split.drift if has_drift else None, sampler, self.deadline
            )
            if not simplified:
                notes.append(f"constraints not simplified ({self.deadline.describe()})")
        verdict, properties, summary, more = _verdict(n, rank_g, found.ranks, has_drift, found.complete, found.stopped)
        return self.result(
            affine=True,
            not_affine=None,
            drift=has_drift,
            fields=tuple(g.name for g in generators),
            ranks=tuple(found.ranks),
            raised_by=tuple(found.raised_by),
            verdict=verdict,
            properties=properties,
            summary=summary,
            constraints=tuple(texts),
            notes=(*notes, *more),
            complete=found.complete,
            stopped=found.stopped,
        )

    def not_affine(self, split: affine.Split) -> ControlAnalysis:
        notes = [self.where()]
        if split.action is not None:
            notes.append(
                f"to analyse it, make `{split.action}` a configuration driven by a new action, "
                f"`d({split.action}) = {split.action}_rate` (the extended model is control-affine)"
            )
        return self.result(
            affine=False,
            not_affine=split.reason,
            drift=None,
            fields=(),
            ranks=(),
            raised_by=(),
            verdict="not control-affine",
            properties=("not control-affine",),
            summary=f"not control-affine: {split.reason}",
            constraints=(),
            notes=tuple(notes),
            complete=True,
            stopped=None,
        )


def _sampling_note(sampler: Sampler) -> str:
    return (
        f"generic ranks: the largest over {len(sampler.points)} random points, exact where the values are "
        f"rational, else at {DIGITS} digits (singular values below {float(RELATIVE_TOLERANCE):g} of the "
        "largest are zero)"
    )


def _growth(ranks: list[int]) -> str:
    """`rank 2 → 3 at depth 1` (the depth where the last rise happened)."""
    last = max((d for d in range(1, len(ranks)) if ranks[d] > ranks[d - 1]), default=0)
    if last == 0:
        return f"rank {ranks[0]}"
    return f"rank {ranks[0]} → {ranks[last]} at depth {last}"


def _verdict(
    n: int, rank_g: int, ranks: list[int], drift: bool, complete: bool, stopped: str | None
) -> tuple[str, tuple[str, ...], str, list[str]]:
    """(verdict, properties, summary, notes) from the ranks."""
    top = ranks[-1]
    grew = top > ranks[0]
    if not complete:
        partial = stopped or f"rank ≥ {top}"
        if top == n:  # cannot happen (full rank completes), kept for safety
            complete = True
        elif drift:
            return "unknown", ("drift",), f"drift · accessibility undecided · {partial}", []
        elif grew:
            notes = ["nonholonomic (brackets raise the rank); controllability undecided: the closure was stopped"]
            return "nonholonomic", ("nonholonomic",), f"nonholonomic · {partial}", notes
        else:
            return "unknown", (), f"unknown · {partial}", []
    if drift:
        stlc = "small-time local controllability is not decided (this is the accessibility rank condition only)"
        if top == n:
            notes = [f"accessible: {{f0, G}} and their brackets span all {n} directions", stlc]
            return "accessible", ("drift", "accessible"), f"drift · accessible · {_growth(ranks)}", notes
        notes = [f"not accessible: the accessibility distribution has rank {top} < {n}", stlc]
        return "not accessible", ("drift", "not accessible"), f"drift · not accessible · {_growth(ranks)}", notes
    if top == n and not grew:
        notes = [
            f"fully actuated: G has rank {n}, every direction is actuated directly (no brackets needed, no "
            "velocity constraint); what robotics calls a holonomic robot"
        ]
        return "controllable", ("fully actuated", "controllable"), f"fully actuated · controllable · rank {n}", notes
    if top == n:
        notes = [f"controllable (Chow–Rashevskii): the Lie-bracket closure of G spans all {n} directions"]
        return (
            "controllable",
            ("nonholonomic", "controllable"),
            f"nonholonomic · controllable · {_growth(ranks)}",
            notes,
        )
    if not grew:
        notes = [
            f"holonomic: G is involutive (Frobenius), so the reachable set from a point is a {rank_g}-dimensional "
            f"submanifold of the {n}-dimensional configuration space"
        ]
        summary = f"holonomic · rank {rank_g} of {n}, involutive · reachable set {rank_g}-dimensional"
        return "holonomic", ("holonomic",), summary, notes
    notes = [
        f"nonholonomic, not controllable: the closure has rank {top} < {n}, so the reachable set from a point is a "
        f"{top}-dimensional submanifold"
    ]
    summary = f"nonholonomic · not controllable · {_growth(ranks)} of {n}"
    return "nonholonomic", ("nonholonomic", "not controllable"), summary, notes


ANALYSED = facts.register("analysed", lambda model: _analyze(model, None, DEFAULT_DEADLINE))
