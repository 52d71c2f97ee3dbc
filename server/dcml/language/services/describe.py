"""Small facts about names that several services show: labels, uses, what an undeclared name could be."""

from __future__ import annotations

import re

from ..builtins import Kind
from ..model import Model, Role
from ..syntax import Decl

_ALL_KINDS = frozenset(Kind)
_CONSTANT = frozenset({Kind.CONST})
_DERIVATIVE_BEFORE = re.compile(r"\bd\s*\(\s*$")


def kind_label(model: Model, decl: Decl) -> str:
    """A short label: parameter, configuration y[3] (differential), constant = 9.81, …"""
    if decl.kind is Kind.CONFIG:
        how = "algebraic" if model.is_algebraic(decl.name) else "differential"
        return f"configuration y[{model.state_index(decl.name)}], {how}"
    if decl.kind is Kind.CONST and decl.value_text is not None:
        return f"constant = {decl.value_text}"
    return decl.kind.noun


def uses(model: Model, name: str) -> int:
    """How many times an expression reads `name` (its value or its derivative)."""
    return sum(1 for o in model.index.of(name) if o.role in (Role.USE, Role.DERIVATIVE))


def undeclared_uses(model: Model, text: str) -> dict[str, frozenset[Kind]]:
    """Each name the model uses without declaring it, with the kinds that could declare it:
    only a configuration variable has `d(…)`, only configurations and variables are assigned, only
    a constant may stand in a default or a limit."""
    found: dict[str, frozenset[Kind]] = {}
    targets = {eq.target_span for eq in model.equations}
    values = [expr.span for decl in model.declarations for expr in decl.expressions()]
    for diag in model.diagnostics:
        if diag.code != "DCML302" or not diag.data.get("name"):
            continue
        name = diag.data["name"]
        start = model.absolute(diag.span).offset
        if diag.data.get("derivative") or _DERIVATIVE_BEFORE.search(text, max(0, start - 40), start):
            kinds = frozenset({Kind.CONFIG})
        elif diag.span in targets:
            kinds = frozenset({Kind.CONFIG, Kind.VAR})
        elif any(span.offset <= diag.span.offset < span.end_offset for span in values):
            kinds = _CONSTANT
        else:
            kinds = _ALL_KINDS
        found[name] = found.get(name, _ALL_KINDS) & kinds
    return found


def keyword_offsets(model: Model) -> frozenset[int]:
    """Where `periodic` and `in` stand as keywords (absolute offsets): where the parser took them, in
    declarations; anywhere else these words are names."""
    found = set()
    for decl in model.declarations:
        if decl.periodic_span is not None:
            found.add(model.absolute(decl.periodic_span).offset)
        if decl.bounds is not None:
            found.add(model.absolute(decl.bounds.span).offset)
    return frozenset(found)
