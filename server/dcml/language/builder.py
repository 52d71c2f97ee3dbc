"""Lark callbacks that build syntax nodes during the LALR parse (no intermediate Tree).

Each method is named after a rule or alias of `grammar/dcml.lark` and receives that rule's children:
tokens, or the nodes built for sub-rules.
"""

from __future__ import annotations

from lark import Token, Transformer

from .builtins import Kind
from .positions import Span, token_span
from .syntax import Binary, Bounds, Call, Decl, Derivative, Equation, ModelSyntax, Name, Number, Section, Unary

#: Deeper expressions are refused: downstream walkers (SymPy, code generators) may recurse.
MAX_DEPTH = 256
#: Operators of one precedence level: a chain of them (`a + b - c + …`, `a * b / c * …`) is one
#: level of nesting however long it is, so that long flat sums and products are accepted.
_LEVEL = {"+": 0, "-": 0, "*": 1, "/": 1}


class NestingTooDeep(Exception):
    def __init__(self, span: Span) -> None:
        super().__init__("expression nested too deeply")
        self.span = span


def _depth(depth: int, span: Span) -> int:
    if depth > MAX_DEPTH:
        raise NestingTooDeep(span)
    return depth


class Builder(Transformer):
    # -- expressions ------------------------------------------------------------------------
    def number(self, children):
        (tok,) = children
        return Number(token_span(tok), float(tok), str(tok))

    def name(self, children):
        (tok,) = children
        return Name(token_span(tok), str(tok))

    def derivative(self, children):
        d, name, rpar = children
        return Derivative(token_span(d).to(token_span(rpar)), str(name), token_span(name))

    def call(self, children):
        name, args, rpar = children
        args = tuple(args) if args else ()
        span = token_span(name).to(token_span(rpar))
        depth = _depth(1 + max((a.depth for a in args), default=0), span)
        return Call(span, str(name), token_span(name), args, depth)

    def args(self, children):
        return children

    def binary(self, children):
        left, op, right = children
        span = left.span.to(right.span)
        level = _LEVEL.get(op)
        chained = level is not None and isinstance(left, Binary) and _LEVEL.get(left.op) == level
        depth = max(left.depth if chained else 1 + left.depth, 1 + right.depth)
        return Binary(span, str(op), left, right, _depth(depth, span))

    def unary(self, children):
        op, operand = children
        span = token_span(op).to(operand.span)
        return Unary(span, str(op), operand, _depth(1 + operand.depth, span))

    def group(self, children):
        lpar, inner, rpar = children
        span = token_span(lpar).to(token_span(rpar))
        depth = _depth(1 + inner.depth, span)
        # Rebuilt by hand: dataclasses.replace is several times slower, and this is a hot path.
        # A leaf keeps the span of its name or digits; an operation's span takes in the parentheses.
        if isinstance(inner, Binary):
            return Binary(span, inner.op, inner.left, inner.right, depth)
        if isinstance(inner, Call):
            return Call(span, inner.function, inner.function_span, inner.args, depth)
        if isinstance(inner, Unary):
            return Unary(span, inner.op, inner.operand, depth)
        if isinstance(inner, Name):
            return Name(inner.span, inner.name, depth)
        if isinstance(inner, Number):
            return Number(inner.span, inner.value, inner.text, depth)
        return Derivative(inner.span, inner.name, inner.name_span, depth)

    # -- equations --------------------------------------------------------------------------
    def assign(self, children):
        target, expr, semi = children
        span = token_span(target).to(token_span(semi))
        return Equation(span, str(target), token_span(target), False, expr)

    def assign_derivative(self, children):
        d, target, _rpar, expr, semi = children
        span = token_span(d).to(token_span(semi))
        return Equation(span, str(target), token_span(target), True, expr)

    # -- sections ---------------------------------------------------------------------------
    def names(self, children):
        return children

    def consts(self, children):
        return children

    def sign(self, children):
        return children[0]

    def const(self, children):
        name = children[0]
        number, periodic, bounds = children[-3:]
        sign = str(children[1]) if len(children) == 5 else ""
        value = -float(number) if sign == "-" else float(number)
        if periodic is None and bounds is None:
            return Decl(str(name), token_span(name), Kind.CONST, None, value, sign + str(number))
        return Decl(
            str(name),
            token_span(name),
            Kind.CONST,
            None,
            value,
            sign + str(number),
            bounds=bounds,
            periodic=periodic is not None,
            periodic_span=None if periodic is None else token_span(periodic),
        )

    def decl(self, children):
        # (name token, default, `periodic` token, bounds): the section knows the kind.
        return children

    def default(self, children):
        return children[0]

    def bounds(self, children):
        in_, _lsqb, lower, upper, close = children
        return Bounds(lower, upper, None, None, close.type == "RPAR", token_span(in_).to(token_span(close)))

    def package_name(self, children):
        return ".".join(str(t) for t in children), token_span(children[0]).to(token_span(children[-1]))

    def package_section(self, children):
        keyword, (package, _span), semi = children
        kspan = token_span(keyword)
        return Section("PACKAGE", kspan.to(token_span(semi)), kspan, (), package)

    def name_section(self, children):
        keyword, names, semi = children
        kind = Kind(str(keyword))
        kspan = token_span(keyword)
        decls = tuple(
            Decl(str(t), token_span(t), kind)
            if default is None and periodic is None and bounds is None
            else Decl(
                str(t),
                token_span(t),
                kind,
                default=default,
                bounds=bounds,
                periodic=periodic is not None,
                periodic_span=None if periodic is None else token_span(periodic),
            )
            for t, default, periodic, bounds in names
        )
        return Section(kind.value, kspan.to(token_span(semi)), kspan, decls)

    def const_section(self, children):
        keyword, consts, semi = children
        kspan = token_span(keyword)
        return Section("CONST", kspan.to(token_span(semi)), kspan, tuple(consts))

    # -- models -----------------------------------------------------------------------------
    def header(self, children):
        begin, name = children
        return token_span(begin), str(name), token_span(name)

    def end(self, children):
        end, semi = children
        return token_span(end).to(token_span(semi))

    def model(self, children):
        (begin_span, name, name_span), *items, end_span = children
        return ModelSyntax(name, name_span, begin_span.to(end_span), begin_span, None, tuple(items), end_span)

    def document(self, children):
        return children


__all__ = ["MAX_DEPTH", "Builder", "NestingTooDeep", "Token"]
