"""Where the cursor is, grammatically: the basis of completion and signature help.

The checked model says which names exist; what may be typed at a point depends on the statement
being written, which is usually broken. So the statement is re-read here from tokens: from the
start of the enclosing model (or the end of the previous one) to the cursor.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass, replace
from enum import StrEnum

from ..builtins import SECTIONS
from ..document import Document
from ..model import Model
from ..statements import split
from .editor_lexer import T, Token, code_tokens, comment_at


class Place(StrEnum):
    NOTHING = "nothing"  # in a comment, a number, after a complete operand, where a new name goes…
    TOP = "top"  # between models: a new model may start
    STATEMENT = "statement"  # start of a statement inside a model
    DECLARATION = "declaration"  # a new name in a section's list
    DECLARED = "declared"  # after a declared name (or its default, or `periodic`): what may follow it
    VALUE = "value"  # an operand in a default or a limit: a constant expression
    DERIVATIVE_TARGET = "derivative-target"  # `d(|` at the start of an equation
    DERIVATIVE = "derivative"  # `d(|` inside an expression
    EXPRESSION = "expression"  # an operand inside an expression


_OPERAND_BEFORE = frozenset({"=", "+", "-", "*", "/", "^", "(", ","})


@dataclass(frozen=True)
class Call:
    function: str
    argument: int  # index of the argument the cursor is in
    start: int  # offset of the function's name


@dataclass(frozen=True)
class CursorContext:
    place: Place
    offset: int
    model: Model | None = None
    #: The identifier being typed, ending at the cursor, and where it starts.
    prefix: str = ""
    prefix_start: int = 0
    #: DECLARATION, DECLARED, VALUE: the section keyword.
    section: str | None = None
    #: DECLARED, VALUE: the name being declared; DECLARED: the clauses that may still follow it, in
    #: their order (`=`, `periodic`, `in`: the grammar's, whatever the section; completion filters).
    declared: str | None = None
    follows: tuple[str, ...] = ()
    #: Inside an equation: its target and whether it is `d(target)`.
    target: str | None = None
    derivative: bool = False
    #: The innermost unclosed function call around the cursor.
    call: Call | None = None


def model_before(document: Document, offset: int) -> tuple[Model | None, int, bool]:
    """The last model starting at or before `offset`, where to start reading, and whether the
    offset is inside that model (before the end of its `END;`)."""
    models = document.models
    starts = [m.absolute(m.syntax.begin_span).offset for m in models]
    i = bisect_right(starts, offset) - 1
    if i < 0:
        return None, 0, False
    model = models[i]
    end = model.syntax.end_span
    if end is None:
        return model, starts[i], True
    end_offset = model.absolute(end).end_offset
    closed = document.text[end_offset - 1 : end_offset] == ";"  # `END` without its `;` is not closed yet
    if offset < end_offset or not closed:
        return model, starts[i], True
    return model, end_offset, False


def context_at(document: Document, offset: int) -> CursorContext:
    text = document.text
    offset = max(0, min(offset, len(text)))
    model, start, inside = model_before(document, offset)
    if comment_at(text, start, offset):
        return CursorContext(Place.NOTHING, offset, model)
    toks = code_tokens(text, start, offset)
    prefix, prefix_start = "", offset
    if toks and toks[-1].end == offset:
        last = toks[-1]
        if last.type is T.NAME:
            prefix, prefix_start = last.text, last.start
            toks.pop()
        elif last.type is T.NUMBER or last.text == ".":
            return CursorContext(Place.NOTHING, offset, model)
    in_model, statement = _statement(toks, inside)
    found = _classify(statement, in_model)
    return replace(found, offset=offset, model=model if inside else None, prefix=prefix, prefix_start=prefix_start)


def _statement(toks: list[Token], inside: bool) -> tuple[bool, list[Token]]:
    """Whether the cursor is inside a model, and the tokens of the statement it is in (cut as the
    parser cuts them, `statements.split`)."""
    in_model = inside
    done, statement = split(toks, _terminal)
    for complete in done:
        head = complete[0].terminal
        if head == "BEGIN":
            in_model = True
        elif head == "END" and complete[-1].terminal == "SEMI":
            in_model = False
    if statement and statement[0].terminal == "BEGIN":
        in_model = True
    return in_model, statement


def _terminal(tok: Token) -> str:
    return tok.terminal


def _classify(st: list[Token], in_model: bool) -> CursorContext:
    """Where the end of statement `st` is (offset, model and prefix are filled in by the caller)."""
    if not in_model:
        return CursorContext(Place.TOP, 0)
    if not st:
        return CursorContext(Place.STATEMENT, 0)
    head = st[0].text
    section = SECTIONS.get(head)
    if section is not None:
        if len(st) >= 2 and st[1].text == ":" and section.kind is not None:
            return _declaration(head, st[2:])
        return CursorContext(Place.NOTHING, 0)
    if st[0].type is not T.NAME or st[0].is_keyword:
        return CursorContext(Place.NOTHING, 0)
    derivative = head == "d" and len(st) >= 2 and st[1].text == "("
    if derivative:
        if len(st) == 2:
            return CursorContext(Place.DERIVATIVE_TARGET, 0, derivative=True)
        target = st[2].text if st[2].type is T.NAME else None
    else:
        target = head
    equal = next((i for i, t in enumerate(st) if t.text == "="), None)
    if equal is None:
        return CursorContext(Place.NOTHING, 0)
    expr = st[equal + 1 :]
    call = _call(expr)
    last = expr[-1] if expr else st[equal]
    if last.text not in _OPERAND_BEFORE:
        place = Place.NOTHING
    elif last.text == "(" and len(expr) >= 2 and expr[-2].text == "d":
        place = Place.DERIVATIVE
    else:
        place = Place.EXPRESSION
    return CursorContext(place, 0, target=target, derivative=derivative, call=call)


#: What may follow each part of a declaration, `name [= default] [periodic] [in interval]`.
_FOLLOWS = {"name": ("=", "periodic", "in"), "default": ("periodic", "in"), "periodic": ("in",)}
_CONTEXTUAL = ("periodic", "in")


def _declaration(section: str, toks: list[Token]) -> CursorContext:
    """The end of a declaration list (the tokens after `SECTION :`), read as the parser reads it:
    entries separated by top-level commas, `in` and `periodic` keywords only right after a name or
    a complete default, a comma inside `(…)` or `[…]` separating arguments or the two limits."""
    part = "start"  # start (a new name goes here), name, default, periodic, in, interval, closed, broken
    name: str | None = None
    brackets: list[str] = []  # the open `(` and `[`
    expr: list[Token] = []  # the default or limit expression being read
    for tok in toks:
        text = tok.text
        if brackets:
            if text in ("(", "["):
                brackets.append(text)
            elif text in (")", "]"):
                brackets.pop()
                if not brackets and part == "interval":
                    part = "closed"
            expr.append(tok)
            continue
        if text == ",":
            part, name, expr = "start", None, []
        elif part == "start":
            part, name = ("name", tok.text) if tok.type is T.NAME and not tok.is_keyword else ("broken", None)
        elif text == "=" and part == "name":
            part, expr = "default", []
        elif text in _CONTEXTUAL and part in _FOLLOWS and text in _FOLLOWS[part] and _complete(part, expr):
            part = text
        elif text == "[" and part == "in":
            part, expr = "interval", []
            brackets.append("[")
        elif part == "default":
            if text == "(":
                brackets.append(text)
            expr.append(tok)
        else:
            part = "broken"
    if brackets:
        if not expr or expr[-1].text in _OPERAND_BEFORE or expr[-1].text == "[":
            return CursorContext(Place.VALUE, 0, section=section, declared=name, call=_call(expr))
        return CursorContext(Place.NOTHING, 0, section=section, declared=name, call=_call(expr))
    if part == "start":
        return CursorContext(Place.DECLARATION, 0, section=section)
    if part == "default" and not _complete(part, expr):
        # A constant's value is a number, not an expression: nothing to offer there.
        operand = section != "CONST" and (not expr or expr[-1].text in _OPERAND_BEFORE)
        place = Place.VALUE if operand else Place.NOTHING
        return CursorContext(place, 0, section=section, declared=name)
    if part in _FOLLOWS:
        return CursorContext(Place.DECLARED, 0, section=section, declared=name, follows=_FOLLOWS[part])
    return CursorContext(Place.NOTHING, 0, section=section, declared=name)


def _complete(part: str, expr: list[Token]) -> bool:
    """True when a default being read ends with a complete operand (so a keyword may follow)."""
    return part != "default" or (bool(expr) and expr[-1].text not in _OPERAND_BEFORE)


def _call(expr: list[Token]) -> Call | None:
    stack: list[list] = []  # [function name or None for a parenthesis or d(…), argument index, start]
    for i, tok in enumerate(expr):
        if tok.text == "(":
            before = expr[i - 1] if i else None
            named = before is not None and before.type is T.NAME and before.text != "d" and not before.is_keyword
            stack.append([before.text if named else None, 0, before.start if named else tok.start])
        elif tok.text == "," and stack:
            stack[-1][1] += 1
        elif tok.text == ")" and stack:
            stack.pop()
    for name, argument, start in reversed(stack):
        if name is not None:
            return Call(name, argument, start)
    return None
