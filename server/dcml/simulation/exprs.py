"""DCML expressions outside a model: parsed by the core's parser, evaluated by walking the syntax
tree (never `eval`), or printed to C for the native engine.

Used for actions written as expressions (of `t`, the configurations and the parameters) and to
evaluate a model's own equations one by one when a simulation meets a bad value. Arithmetic
follows IEEE 754 as the generated C does: a domain error gives NaN, an overflow infinity, never an
exception, so both engines see the same values.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from ..language.builtins import CONSTANTS, FUNCTIONS
from ..language.syntax import Binary, Call, Derivative, Expr, Name, Number, Unary, walk

#: What a name reads: ("t",), ("y", index), ("p", index) or ("value", number).
Slot = tuple


class ExpressionError(ValueError):
    """An expression that cannot be used; the message says where and why."""


def parse(text: str) -> Expr:
    """The syntax tree of one DCML expression, with the core's lexer and parser. Anything but a
    single expression (a `;`, a second statement, a stray character) is refused."""
    from ..language.builder import NestingTooDeep
    from ..language.grammar import driver, lexer
    from ..language.lalr import ParseError
    from ..language.syntax import Equation

    prefix = "value = "
    tokens, stray = lexer().tokenize(f"{prefix}{text}\n;")
    if stray:
        offset = stray[0][0] - len(prefix)
        raise ExpressionError(f"`{text}`: unexpected character {text[offset]!r} at column {offset + 1}")
    if len(tokens) <= 3:
        raise ExpressionError("an empty expression")
    try:
        statement = driver().parse(tokens, "statement")
    except NestingTooDeep:
        raise ExpressionError(f"`{text}`: nested too deeply") from None
    except ParseError:
        raise ExpressionError(f"`{text}` is not a DCML expression (write e.g. `0.5 * sin(t)`)") from None
    if not isinstance(statement, Equation) or statement.expr is None:
        raise ExpressionError(f"`{text}` is not a DCML expression")
    for node in walk(statement.expr):
        if isinstance(node, Number) and not math.isfinite(node.value):
            raise ExpressionError(
                f"`{text}`: the number {node.text} is not finite (a double ends near 1.8e308): write a finite number"
            )
    return statement.expr


def names(expr: Expr) -> list[str]:
    """The names an expression reads, in text order, once each (functions excluded)."""
    seen: dict[str, None] = {}
    for node in walk(expr):
        if isinstance(node, Name):
            seen.setdefault(node.name, None)
        elif isinstance(node, Derivative):
            raise ExpressionError(f"`d({node.name})` cannot be used here: only values, not derivatives")
    return list(seen)


def check_calls(expr: Expr) -> None:
    """Every call is to a DCML function with the right number of arguments."""
    for node in walk(expr):
        if isinstance(node, Call):
            function = FUNCTIONS.get(node.function)
            if function is None:
                raise ExpressionError(f"unknown function `{node.function}` (DCML has {', '.join(FUNCTIONS)})")
            if len(node.args) != len(function.params):
                raise ExpressionError(
                    f"`{node.function}` takes {len(function.params)} argument(s), got {len(node.args)}"
                )


# -- evaluation ----------------------------------------------------------------------------------


def _ieee(function: Callable[..., float]) -> Callable[..., float]:
    def safe(*args: float) -> float:
        try:
            return function(*args)
        except ValueError:  # math domain error
            return math.nan
        except OverflowError:
            return math.inf
        except ZeroDivisionError:
            return math.nan

    return safe


def _divide(a: float, b: float) -> float:
    if b == 0.0:
        if a == 0.0 or math.isnan(a):
            return math.nan
        return math.copysign(math.inf, a) * math.copysign(1.0, b)
    return a / b


def _power(a: float, b: float) -> float:
    try:
        value = math.pow(a, b)
    except ValueError:
        return math.nan
    except OverflowError:
        return math.inf
    except ZeroDivisionError:  # 0 ** negative
        return math.inf
    return value


def _sign(x: float) -> float:
    return float((x > 0) - (x < 0))


def _fmin(a: float, b: float) -> float:  # C's fmin: a NaN argument gives the other
    return b if math.isnan(a) else a if math.isnan(b) else min(a, b)


def _fmax(a: float, b: float) -> float:
    return b if math.isnan(a) else a if math.isnan(b) else max(a, b)


_FUNCTIONS: dict[str, Callable[..., float]] = {
    **{name: _ieee(getattr(math, name)) for name in FUNCTIONS if hasattr(math, name) and name not in ("pow",)},
    "abs": math.fabs,
    "sign": _sign,
    "pow": _power,
    "min": _fmin,
    "max": _fmax,
}
_ARITHMETIC: dict[str, Callable[[float, float], float]] = {
    "+": lambda a, b: a + b,
    "-": lambda a, b: a - b,
    "*": lambda a, b: a * b,
    "/": _divide,
    "^": _power,
}

Evaluator = Callable[[float, "object", "object"], float]


def evaluator(expr: Expr, resolve: Callable[[str], Slot]) -> Evaluator:
    """A function (t, y, p) -> float computing `expr`, built by one walk of the tree into closures;
    `resolve` says where each name's value is (see `Slot`)."""
    check_calls(expr)

    def build(node: Expr) -> Evaluator:
        if isinstance(node, Number):
            value = node.value
            return lambda t, y, p: value
        if isinstance(node, Name):
            slot = resolve(node.name)
            if slot[0] == "t":
                return lambda t, y, p: t
            if slot[0] == "y":
                i = slot[1]
                return lambda t, y, p: float(y[i])
            if slot[0] == "p":
                j = slot[1]
                return lambda t, y, p: float(p[j])
            value = float(slot[1])
            return lambda t, y, p: value
        if isinstance(node, Unary):
            inner = build(node.operand)
            return (lambda t, y, p: -inner(t, y, p)) if node.op == "-" else inner
        if isinstance(node, Binary):
            base, rest = chain(node)
            if len(rest) == 1:
                left, right, op = build(base), build(rest[0][1]), _ARITHMETIC[node.op]
                return lambda t, y, p: op(left(t, y, p), right(t, y, p))
            return _folded(build(base), [(_ARITHMETIC[o], build(r)) for o, r in rest])
        if isinstance(node, Call):
            args = [build(a) for a in node.args]
            function = _FUNCTIONS[node.function]
            if len(args) == 1:
                (a,) = args
                return lambda t, y, p: function(a(t, y, p))
            a, b = args
            return lambda t, y, p: function(a(t, y, p), b(t, y, p))
        raise ExpressionError(f"`d({node.name})` cannot be used here")  # Derivative

    return build(expr)


def _folded(first: Evaluator, rest: list[tuple[Callable[[float, float], float], Evaluator]]) -> Evaluator:
    """A chain `a + b - c + …` (or of `*` and `/`) evaluated left to right in a loop, as C groups it."""

    def run(t, y, p) -> float:
        value = first(t, y, p)
        for op, term in rest:
            value = op(value, term(t, y, p))
        return value

    return run


#: Operators of one precedence level, whose left-associative chains are folded into one loop (the
#: parser counts such a chain as one level of nesting, however long: a sum of 1,200 terms is flat).
_LEVEL = {"+": 0, "-": 0, "*": 1, "/": 1}


def chain(node: Binary) -> tuple[Expr, list[tuple[str, Expr]]]:
    """`a + b - c` as (a, [("+", b), ("-", c)]): the left operands followed down while they are
    operators of `node`'s level (without recursion), the right ones kept as they are."""
    level = _LEVEL.get(node.op)
    rest: list[tuple[str, Expr]] = []
    current: Expr = node
    while isinstance(current, Binary) and (current is node or (level is not None and _LEVEL.get(current.op) == level)):
        rest.append((current.op, current.right))
        current = current.left
    rest.reverse()
    return current, rest


def evaluate(expr: Expr, values: Mapping[str, float]) -> float:
    """`expr` with every name taken from `values` (constants of the language filling the rest)."""

    def resolve(name: str) -> Slot:
        if name in values:
            return ("value", values[name])
        if name in CONSTANTS:
            return ("value", CONSTANTS[name].value)
        raise ExpressionError(f"unknown name `{name}`")

    return evaluator(expr, resolve)(0.0, (), ())


# -- printing to C -------------------------------------------------------------------------------

_C_FUNCTIONS = {"abs": "fabs", "min": "fmin", "max": "fmax", "sign": "dcml_sign"}
#: Helpers the printed C may call, defined once in the native engine's source.
C_HELPERS = "static double dcml_sign(double x) { return (double)((x > 0) - (x < 0)); }\n"


@dataclass(frozen=True)
class CNames:
    """How a name is spelled in C (from `resolve`): time `t`, state `y[i]`, parameter `p[j]`."""

    resolve: Callable[[str], Slot]

    def __call__(self, name: str) -> str:
        slot = self.resolve(name)
        if slot[0] == "t":
            return "t"
        if slot[0] in ("y", "p"):
            return f"{slot[0]}[{int(slot[1])}]"
        return c_double(float(slot[1]))


def c_double(value: float) -> str:
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "HUGE_VAL" if value > 0 else "(-HUGE_VAL)"
    return repr(float(value))


def to_c(expr: Expr, resolve: Callable[[str], Slot]) -> str:
    """`expr` as a C expression over `t`, `y[]` and `p[]` (built from numbers and checked names
    only, never from the text)."""
    check_calls(expr)
    spell = CNames(resolve)

    def build(node: Expr) -> str:
        if isinstance(node, Number):
            return c_double(node.value)
        if isinstance(node, Name):
            return spell(node.name)
        if isinstance(node, Unary):
            return f"({node.op}{build(node.operand)})"
        if isinstance(node, Binary):
            if node.op == "^":
                return f"pow({build(node.left)}, {build(node.right)})"
            base, rest = chain(node)  # C groups `a + b - c` as (a + b) - c, as the tree does
            return "(" + build(base) + "".join(f" {op} {build(right)}" for op, right in rest) + ")"
        if isinstance(node, Call):
            args = ", ".join(build(a) for a in node.args)
            return f"{_C_FUNCTIONS.get(node.function, node.function)}({args})"
        raise ExpressionError(f"`d({node.name})` cannot be used here")

    return build(expr)
