"""SymPy functions for the builtins whose SymPy counterparts would change meaning.

SymPy's `Abs`, `sign`, `Min` and `Max` assume nothing about real-valuedness and differentiate an
argument that is not provably real into `re`/`im`/`atan2` terms (try `Abs(sqrt(x)).diff(x)`), and
SymPy has no `hypot`. DCML is real arithmetic, so these small functions carry the real meaning and
the derivatives used for Jacobians (taken almost everywhere: the derivative of `sign` is 0, that
of `abs` is `sign`, that of `max(a, b)` is a step with value 1/2 at a tie).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import sympy
from sympy import Function, S

from ..language.builtins import FUNCTIONS as BUILTINS


class Sign(Function):
    """sign(x): -1, 0 or 1 (sign(0) = 0 in every target)."""

    nargs = 1
    is_real = True

    @classmethod
    def eval(cls, x):
        if x.is_Number:
            return sympy.sign(x)
        return None

    def fdiff(self, argindex=1):
        return S.Zero


class Step(Function):
    """The unit step with value 1/2 at 0: the derivative of max and min."""

    nargs = 1
    is_real = True

    @classmethod
    def eval(cls, x):
        if x.is_Number:
            return S.Half if x.is_zero else (S.One if x.is_positive else S.Zero)
        return None

    def fdiff(self, argindex=1):
        return S.Zero


class Abs(Function):
    nargs = 1
    is_real = True

    @classmethod
    def eval(cls, x):
        if x.is_Number:
            return abs(x)
        return None

    def fdiff(self, argindex=1):
        return Sign(self.args[0])


class Maximum(Function):
    nargs = 2
    is_real = True

    @classmethod
    def eval(cls, a, b):
        if a.is_Number and b.is_Number:
            return max(a, b)
        if a == b:
            return a
        return None

    def fdiff(self, argindex=1):
        a, b = self.args
        return Step(a - b) if argindex == 1 else Step(b - a)


class Minimum(Function):
    nargs = 2
    is_real = True

    @classmethod
    def eval(cls, a, b):
        if a.is_Number and b.is_Number:
            return min(a, b)
        if a == b:
            return a
        return None

    def fdiff(self, argindex=1):
        a, b = self.args
        return Step(b - a) if argindex == 1 else Step(a - b)


class Hypot(Function):
    """hypot(x, y) = sqrt(x² + y²), computed without overflow by every target's library."""

    nargs = 2
    is_real = True

    @classmethod
    def eval(cls, x, y):
        if x.is_Number and y.is_Number:
            return sympy.sqrt(x**2 + y**2)
        return None

    def fdiff(self, argindex=1):
        return self.args[argindex - 1] / self


class Fmod(Function):
    """C's fmod(a, b): the remainder of a/b truncated toward zero, with the sign of a (exact in
    IEEE arithmetic, so every target computes the same double). Not a builtin of the language: the
    projection's wrap of periodic configurations is written with it (`wrap`)."""

    nargs = 2
    is_real = True

    @classmethod
    def eval(cls, a, b):
        if a.is_Number and b.is_Number and b != 0:
            return sympy.Float(math.fmod(float(a), float(b)))
        return None

    def fdiff(self, argindex=1):
        # fmod(a, b) - a is piecewise constant in a: the derivative is 1 almost everywhere (the
        # wrap of a periodic configuration is a translation by a multiple of its period). The
        # period is a number, so nothing differentiates with respect to b.
        if argindex != 1:
            raise sympy.ArgumentIndexError(self, argindex)
        return S.One


def wrap(value: sympy.Expr, lower: float, upper: float) -> sympy.Expr:
    """`value` wrapped into [lower, upper): lower + fmod(fmod(value - lower, P) + P, P) with
    P = upper - lower. The one formula of every target's projection (the inner fmod is in (-P, P),
    so adding P makes it non-negative before the outer one). The numbers are doubles computed here
    once, so no target folds them differently."""
    period = upper - lower
    return lower + Fmod(Fmod(value - lower, period) + period, period)


#: The builtins whose SymPy function has another name, or is one of the real-valued ones above.
_SPECIAL = {"abs": Abs, "sign": Sign, "pow": sympy.Pow, "hypot": Hypot, "min": Minimum, "max": Maximum}

#: DCML builtin function name → SymPy callable, for every function of the language's one table
#: (`dcml.language.builtins.FUNCTIONS`); the others are SymPy's function of the same name.
FUNCTIONS: dict[str, Callable] = {name: _SPECIAL.get(name) or getattr(sympy, name) for name in BUILTINS}

#: SymPy function class → the builtin it stands for (how printers look up a call's target function).
#: `sqrt` and `pow` are not classes: SymPy writes them as powers.
BUILTIN_OF: dict[type, str] = {
    f: name for name, f in FUNCTIONS.items() if isinstance(f, type) and issubclass(f, sympy.Function)
}

CONSTANTS = {"pi": sympy.pi, "e": sympy.E}
