"""Constant folding, to find the numbers a model cannot compute: a literal too large for a double
(`1e400`), and operations on constants whose value is not a finite real number (`asin(2)`,
`sqrt(-1)`, `log(0)`, `(-8) ^ (1/3)`, `exp(1000)`, `1e308 * 10`).

Only the constant parts of an expression are evaluated (numbers, `pi`, `e` and the model's
constants), with Python's `math` module, which computes what the generated code will: IEEE doubles.
No recursion: flat sums may be thousands of terms long.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import NamedTuple

from .builtins import FUNCTIONS
from .syntax import Binary, Call, Expr, Name, Number, Unary

LARGEST = "about 1.8e308, the largest double"


class FoldFailure(NamedTuple):
    node: Expr  # the smallest part of the expression that fails
    reason: str  # what is wrong, in words, to follow the quoted expression


def _sign(x: float) -> float:
    return float((x > 0) - (x < 0))


_FUNCTIONS: dict[str, Callable[..., float]] = {
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "asin": math.asin,
    "acos": math.acos,
    "atan": math.atan,
    "sinh": math.sinh,
    "cosh": math.cosh,
    "tanh": math.tanh,
    "exp": math.exp,
    "log": math.log,
    "sqrt": math.sqrt,
    "abs": math.fabs,
    "sign": _sign,
    "atan2": math.atan2,
    "pow": math.pow,
    "hypot": math.hypot,
    "min": min,
    "max": max,
}
assert set(_FUNCTIONS) == set(FUNCTIONS), "every built-in function can be folded"

_BINARY: dict[str, Callable[[float, float], float]] = {
    "+": lambda a, b: a + b,
    "-": lambda a, b: a - b,
    "*": lambda a, b: a * b,
    "/": lambda a, b: a / b,
    "^": math.pow,
}


def fold(nodes: list[Expr], constants: Mapping[str, float]) -> list[FoldFailure]:
    """The parts of an expression that have no finite real value; `nodes` is the expression's
    `walk` (parents before children). Each failure is reported once: an expression around a failed
    part is not reported again. A division by a literal zero is left to its own warning."""
    return evaluate(nodes, constants)[1]


def evaluate(nodes: list[Expr], constants: Mapping[str, float]) -> tuple[float | None, list[FoldFailure]]:
    """The value of a whole expression (`nodes`, its `walk`), None when some part of it is not a
    constant or has no finite real value, and the problems `fold` reports."""
    problems: list[FoldFailure] = []
    # In reverse, a walk lists every node after all of its descendants, and a node's children
    # come out of a stack in their order: a stack machine evaluates it in one pass, no recursion.
    stack: list[float | None] = []
    push, pop = stack.append, stack.pop
    for node in reversed(nodes):
        kind = type(node)
        if kind is Name:
            push(constants.get(node.name))  # type: ignore[union-attr]
        elif kind is Number:
            if math.isfinite(node.value):  # type: ignore[union-attr]
                push(node.value)  # type: ignore[union-attr]
            else:
                push(None)
                problems.append(FoldFailure(node, f"is out of range (larger than {LARGEST})"))
        elif kind is Binary:
            left, right = pop(), pop()
            if left is None or right is None:
                push(None)
                continue
            value, reason = _apply(node, [left, right])
            push(value)
            if reason:
                problems.append(FoldFailure(node, reason))
        elif kind is Unary:
            operand = pop()
            push(None if operand is None else -operand if node.op == "-" else operand)  # type: ignore[union-attr]
        elif kind is Call:
            args = [pop() for _ in node.args]  # type: ignore[union-attr]
            if None in args:
                push(None)
                continue
            value, reason = _apply(node, args)  # type: ignore[arg-type]
            push(value)
            if reason:
                problems.append(FoldFailure(node, reason))
        else:  # d(x)
            push(None)
    return (stack[0] if len(stack) == 1 else None), problems


def _apply(node: Expr, args: list[float]) -> tuple[float | None, str]:
    """The value of an operation on constants, or None and why there is none ("" when the
    reason is reported elsewhere)."""
    try:
        if isinstance(node, Unary):
            value = -args[0] if node.op == "-" else args[0]
        elif isinstance(node, Binary):
            if node.op == "/" and isinstance(node.right, Number) and node.right.value == 0:
                return None, ""  # DCML505 warns about it
            value = _BINARY[node.op](*args)
        else:
            assert isinstance(node, Call)
            function = _FUNCTIONS.get(node.function)
            if function is None or len(args) != FUNCTIONS[node.function].arity:
                return None, ""  # DCML306 / DCML307
            value = function(*args)
    except ZeroDivisionError:
        return None, "divides by zero"
    except OverflowError:
        return None, f"is too large for a double ({LARGEST})"
    except ValueError:
        return None, f"has no real value ({_domain(node, args)})"
    if math.isinf(value):
        return None, f"is too large for a double ({LARGEST})"
    if math.isnan(value):
        return None, "is not a number (NaN)"
    return value, ""


def _domain(node: Expr, args: list[float]) -> str:
    if isinstance(node, Call) and node.function != "pow":
        # the documented domain, e.g. "x in [-1, 1]" from "Arc sine of x, …; x in [-1, 1]."
        _, known, domain = FUNCTIONS[node.function].doc.rstrip(".").rpartition("; ")
        return f"`{node.function}` takes {domain}" if known else f"`{node.function}` is not defined there"
    return "zero to a negative power" if args[0] == 0 else "a negative number to a power that is not an integer"
