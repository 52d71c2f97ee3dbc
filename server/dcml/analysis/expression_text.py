"""SymPy expressions printed back as DCML expression text (`sin(theta) * d(x) - cos(theta) * d(y)`):
the language's operators with spaces, `^` for powers, `sqrt`, the builtins' own names (`abs`, `max`,
`hypot`…, not SymPy's classes), `pi` and `e`, and numbers that read back as the same value."""

from __future__ import annotations

import sympy
from sympy.printing.precedence import PRECEDENCE, precedence
from sympy.printing.str import StrPrinter

from ..symbolic.functions import BUILTIN_OF


class _DcmlPrinter(StrPrinter):
    def _print_Pow(self, expr: sympy.Pow, rational: bool = False) -> str:
        base, exponent = expr.args
        if exponent == sympy.S.Half:
            return f"sqrt({self._print(base)})"
        if exponent.is_Number and exponent.is_negative:
            inverse = sympy.Pow(base, -exponent, evaluate=False)
            return "1/" + self.parenthesize(inverse, PRECEDENCE["Mul"], strict=True)
        left = self.parenthesize(base, PRECEDENCE["Pow"], strict=True)
        right = self.parenthesize(exponent, PRECEDENCE["Pow"], strict=True)
        return f"{left}^{right}"

    def _print_Function(self, expr: sympy.Function) -> str:
        name = BUILTIN_OF.get(type(expr), type(expr).__name__.lower())
        return f"{name}(" + ", ".join(self._print(a) for a in expr.args) + ")"

    def _print_Exp1(self, expr) -> str:
        return "e"

    def _print_Float(self, expr: sympy.Float) -> str:
        return repr(float(expr))

    def _print_Symbol(self, expr: sympy.Symbol) -> str:
        return expr.name


_PRINTER = _DcmlPrinter({"order": "none"})


def dcml_text(expr: sympy.Expr) -> str:
    """`expr` as DCML expression text, operators spaced as the formatter writes them."""
    compact = _PRINTER.doprint(expr)
    # DCML names never contain these characters, and powers print as `^`, so no `**` remains.
    for op in ("*", "/", "^"):
        compact = compact.replace(op, f" {op} ")
    return compact


def linear_form(coefficients: list[sympy.Expr], terms: list[str]) -> str:
    """Σ coefficient · term in the order given (`sin(theta) * d(x) - cos(theta) * d(y)`), zero
    coefficients left out; a sum as a coefficient is bracketed."""
    out = ""
    for coefficient, term in zip(coefficients, terms, strict=True):
        if coefficient == 0:
            continue
        negative = coefficient.could_extract_minus_sign()
        magnitude = -coefficient if negative else coefficient
        if magnitude == 1:
            piece = term
        else:
            text = dcml_text(magnitude)
            if precedence(magnitude) < PRECEDENCE["Mul"]:
                text = f"({text})"
            piece = f"{text} * {term}"
        if not out:
            out = f"-{piece}" if negative else piece
        else:
            out += f" - {piece}" if negative else f" + {piece}"
    return out or "0"
