"""Completion candidates by position, as plain data.

Only what is valid at the cursor is offered: the section keywords that may still come there (in
the paper's order), the names an expression may read, configuration variables after `d(`, the
equations still missing at the start of a statement, the undeclared names when a declaration list
is being written, what may follow a declared name (`= `, `periodic`, `in [`, as its section
allows), only constants and functions in a default or a limit, functions with their signature, and
a model skeleton between models.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from ..builtins import CONSTANTS, EQUATIONS_RANK, FUNCTIONS, SECTIONS, Kind
from ..document import Document
from ..model import Model
from ..syntax import Section
from .context import CursorContext, Place, context_at
from .describe import kind_label, undeclared_uses


class ItemKind(StrEnum):
    KEYWORD = "keyword"
    ACTION = "action"
    PARAM = "parameter"
    CONST = "constant"
    CONFIG = "configuration"
    VAR = "variable"
    FUNCTION = "function"
    BUILTIN_CONSTANT = "builtin-constant"
    EQUATION = "equation"
    SNIPPET = "snippet"


_DECL_KINDS = {
    Kind.ACTION: ItemKind.ACTION,
    Kind.PARAM: ItemKind.PARAM,
    Kind.CONST: ItemKind.CONST,
    Kind.CONFIG: ItemKind.CONFIG,
    Kind.VAR: ItemKind.VAR,
}


@dataclass(frozen=True)
class Completion:
    label: str
    kind: ItemKind
    detail: str = ""
    documentation: str = ""  # markdown
    text: str = ""  # what to insert ("" means the label)
    snippet: str = ""  # what to insert where the client takes snippets ("" means `text`)
    filter: str = ""  # what the client matches the typed prefix against ("" means the label)
    group: int = 0  # sort order of groups; the label sorts within a group

    @property
    def insert_text(self) -> str:
        return self.text or self.label


SKELETON = Completion(
    label="BEGIN … END; (new model)",
    kind=ItemKind.SNIPPET,
    detail="model skeleton",
    documentation="A new model: its actions, its configuration and one equation per configuration variable.",
    text="BEGIN Robot\nACTION : v, omega;\nCONFIG : x, y, theta;\nd(x) = v * cos(theta);\nd(y) = v * sin(theta);\n"
    "d(theta) = omega;\nEND;\n",
    snippet="BEGIN ${1:Robot}\nACTION : ${2:v, omega};\nPARAM : ${3:r};\nCONFIG : ${4:x, y, theta};\n"
    "d(${5:x}) = ${0:0};\nEND;\n",
    filter="BEGIN",
)


def completions(document: Document, offset: int) -> list[Completion]:
    return completions_for(document, context_at(document, offset))


def completions_for(document: Document, ctx: CursorContext) -> list[Completion]:
    place = ctx.place
    if place is Place.TOP:
        return [SKELETON, Completion("BEGIN", ItemKind.KEYWORD, "start a model", text="BEGIN ", group=1)]
    if place is Place.NOTHING:
        return []
    model = ctx.model
    if place is Place.STATEMENT:
        return _statement_start(model, ctx.offset)
    if model is None:
        return []
    if place is Place.DECLARATION:
        return _new_names(model, ctx.section or "", document.text)
    if place is Place.DECLARED:
        return _clauses(Kind(ctx.section or ""), ctx.follows)
    if place is Place.VALUE:
        return _constant_operands(model)
    if place is Place.DERIVATIVE_TARGET:
        return [_name(d, model) for d in model.configs if not _has_equation(model, d.name, ctx.offset)]
    if place is Place.DERIVATIVE:
        return [_name(d, model) for d in model.configs]
    return _operands(model, ctx)


def _has_equation(model: Model, name: str, offset: int) -> bool:
    """True when `name` has an equation other than the one being written at `offset`."""
    return any(eq.target == name and not model.absolute(eq.span).contains(offset) for eq in model.equations)


def _statement_start(model: Model | None, offset: int) -> list[Completion]:
    before, after, present = -1, EQUATIONS_RANK + 1, set()
    if model is not None:
        for item in model.syntax.items:
            span = model.absolute(item.span)
            if span.offset < offset <= span.end_offset:
                continue  # the statement being typed
            rank = item.rank
            if isinstance(item, Section):
                present.add(item.keyword)
            if span.end_offset <= offset:
                before = max(before, rank)
            else:
                after = min(after, rank)
    items: list[Completion] = []
    for keyword, section in SECTIONS.items():
        if keyword not in present and before < section.rank < after:
            items.append(_keyword(keyword))
    if model is not None and after > EQUATIONS_RANK:
        items.extend(_missing_equations(model, offset))
    if after > EQUATIONS_RANK and (model is None or model.syntax.end_span is None):
        items.append(Completion("END;", ItemKind.KEYWORD, "end the model", group=3))
    return items


_SECTION_DOCS = {
    "PACKAGE": ("the package of generated code", "PACKAGE : ${1:robotics.models};"),
    "ACTION": ("the actions u: inputs of the model", "ACTION : ${1:v};"),
    "PARAM": ("the parameters p: robot constants set once", "PARAM : ${1:r};"),
    "CONST": ("named numbers", "CONST : ${1:g} = ${2:9.81};"),
    "CONFIG": ("the configuration variables: the state vector y", "CONFIG : ${1:x};"),
    "VAR": ("temporary variables, each defined by one equation", "VAR : ${1:k};"),
}


def _keyword(keyword: str) -> Completion:
    detail, snippet = _SECTION_DOCS[keyword]
    return Completion(keyword, ItemKind.KEYWORD, detail, text=f"{keyword} : ", snippet=snippet, group=0)


def _missing_equations(model: Model, offset: int) -> list[Completion]:
    items = []
    for decl in model.configs:
        if _has_equation(model, decl.name, offset):
            continue
        index = model.state_index(decl.name)
        items.append(
            Completion(
                f"d({decl.name})",
                ItemKind.EQUATION,
                f"derivative of configuration y[{index}]",
                decl.doc or "",
                text=f"d({decl.name}) = ",
                snippet=f"d({decl.name}) = ${{0}};",
                filter=f"d({decl.name})",
                group=1,
            )
        )
        items.append(
            Completion(
                decl.name,
                ItemKind.EQUATION,
                f"algebraic configuration y[{index}]",
                decl.doc or "",
                text=f"{decl.name} = ",
                snippet=f"{decl.name} = ${{0}};",
                group=2,
            )
        )
    for decl in model.variables:
        if not _has_equation(model, decl.name, offset):
            items.append(
                Completion(
                    decl.name,
                    ItemKind.EQUATION,
                    "variable definition",
                    decl.doc or "",
                    text=f"{decl.name} = ",
                    snippet=f"{decl.name} = ${{0}};",
                    group=1,
                )
            )
    return items


def _new_names(model: Model, section: str, text: str) -> list[Completion]:
    """In a declaration list only a new name is valid: offer the names used but not declared
    that this section may declare."""
    kind = Kind(section)
    items = []
    for name, kinds in undeclared_uses(model, text).items():
        if kind in kinds:
            items.append(
                Completion(
                    name,
                    _DECL_KINDS[kind],
                    f"used but not declared: declare as {kind.noun}",
                    text=f"{name} = " if kind is Kind.CONST else name,
                    snippet=f"{name} = ${{1:0}}" if kind is Kind.CONST else "",
                )
            )
    return items


#: Which sections each clause after a declared name belongs in (the checker reports the others).
_CLAUSE_KINDS = {
    "=": frozenset({Kind.PARAM}),
    "periodic": frozenset({Kind.CONFIG}),
    "in": frozenset({Kind.ACTION, Kind.CONFIG, Kind.PARAM}),
}


def _clauses(kind: Kind, follows: tuple[str, ...]) -> list[Completion]:
    """What may follow a declared name there: `= ` (a parameter's default), `periodic` (an angle),
    `in [` (limits; `[lo, hi)` once the name is periodic, the range it wraps into)."""
    items = []
    for clause in follows:
        if kind not in _CLAUSE_KINDS[clause]:
            continue
        if clause == "=":
            items.append(Completion("=", ItemKind.KEYWORD, "default value", _CLAUSE_DOCS["="], "= ", "= ${1:0}"))
        elif clause == "periodic":
            items.append(Completion("periodic", ItemKind.KEYWORD, "an angle: wraps", _CLAUSE_DOCS["periodic"], group=1))
        else:
            periodic = "periodic" not in follows and kind is Kind.CONFIG  # `periodic` already written
            snippet = "in [${1:-pi}, ${2:pi})" if periodic else "in [${1:lo}, ${2:hi}]"
            detail = "the range it wraps into" if periodic else "limits (a closed interval)"
            items.append(Completion("in [", ItemKind.KEYWORD, detail, _CLAUSE_DOCS["in"], "in [", snippet, "in", 2))
    return items


_CLAUSE_DOCS = {
    "=": "The parameter's default value, a constant expression: `L = 2.5`, `r = 0.1 * L0`.",
    "periodic": "The configuration is an angle: its value wraps into [-π, π), or into the range given "
    "with `in [lo, hi)`.",
    "in": "Limits, constant expressions: `in [lo, hi]`; a periodic configuration's range is `in [lo, hi)`.",
}


def _constant_operands(model: Model) -> list[Completion]:
    """A default or a limit is a constant expression: the model's constants, `pi`, `e` and functions."""
    return [_name(d, model) for d in model.constants] + _builtins()


def _builtins() -> list[Completion]:
    """The predefined constants and the functions."""
    items = [
        Completion(name, ItemKind.BUILTIN_CONSTANT, f"= {c.value:.6g}", c.doc, group=2) for name, c in CONSTANTS.items()
    ]
    return items + [function_completion(fn) for fn in FUNCTIONS.values()]


def _name(decl, model: Model) -> Completion:
    return Completion(decl.name, _DECL_KINDS[decl.kind], kind_label(model, decl), decl.doc or "")


def _operands(model: Model, ctx: CursorContext) -> list[Completion]:
    # An algebraic equation or a VAR may not read its own value (a cycle); `d(x) = … x …` may.
    own = ctx.target if not ctx.derivative else None
    items = [_name(d, model) for d in model.symbols.values() if d.name != own]
    items += [
        Completion(
            f"d({d.name})",
            ItemKind.CONFIG,
            f"time derivative of {d.name}",
            text=f"d({d.name})",
            group=1,
        )
        for d in model.configs
        if d.name != own or ctx.derivative
    ]
    return items + _builtins()


def function_completion(fn) -> Completion:
    args = ", ".join(f"${{{i + 1}:{p}}}" for i, p in enumerate(fn.params))
    return Completion(
        fn.name, ItemKind.FUNCTION, fn.signature, fn.doc, text=f"{fn.name}(", snippet=f"{fn.name}({args})", group=3
    )
