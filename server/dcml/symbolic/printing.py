"""Printing kernels for each target language.

Each dialect is a SymPy code printer (C99, C++17, Python, NumPy or CasADi, and a Java one built on
the C99 printer, whose operators Java shares) with one shared layer on top that fixes what must mean the
same in every target:

- every number is a double literal that reads back as the same double (`2.0`, `0.5`, never the
  integer division `1/2`); π and e are literals too (C99 has no M_PI without extensions);
- `sign(0) = 0`; `max`/`min`/`abs`/`hypot`/`atan2`/`pow` map to the target's library function of
  the same meaning; small integer powers become products (`x*x`), exactly as accurate and faster;
- names are looked up in a table the code generator gives (mangled identifiers, `y[2]`, fields…),
  so no DCML identifier is ever printed raw.

Arithmetic (`+ - * /` and negation) is printed by `arithmetic`, identically in every dialect (all
six share C's operators and precedence); the dialect printers print names (`read`), numbers
(`literal`) and calls (`with_placeholders`), which is all `arithmetic` asks of them.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import ClassVar

import sympy
from sympy.printing.c import C99CodePrinter
from sympy.printing.cxx import CXX17CodePrinter
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.precedence import PRECEDENCE
from sympy.printing.pycode import PythonCodePrinter

from ..language.builtins import FUNCTIONS as BUILTINS
from .arithmetic import PLACEHOLDER, write
from .functions import BUILTIN_OF
from .graph import NUMBER, STATE
from .system import Kernel, deep_recursion

_TEMP_PREFIX = "cse."
#: Integer powers up to this exponent are written as products.
_PRODUCT_POWERS = 4


@dataclass(frozen=True)
class Code:
    """A printed kernel: temporaries to assign in order, then one expression per output slot."""

    temporaries: tuple[tuple[str, str], ...]
    outputs: tuple[str, ...]
    #: False where the output is identically zero (Jacobian sparsity).
    nonzero: tuple[bool, ...]
    #: Model names (configurations, actions, parameters, constants) the code reads.
    uses: frozenset[str]
    #: Helper functions the code calls (dialect-specific names, e.g. `dcml_sign` in C).
    helpers: frozenset[str]
    #: Per output, its last operation and the operands (see `arithmetic.write`).
    operations: tuple[tuple[str, tuple[str, ...]] | None, ...] = ()
    #: Per output slot, where it goes (`Kernel.indices`: a position in the vector or the row-major
    #: matrix, or the state index of an algebraic configuration), and the kernel's column count.
    indices: tuple[int, ...] = ()
    cols: int = 1
    #: Which temporaries (by position) each temporary's expression, and each output, reads:
    #: from the operation graph, for targets that schedule statements themselves (NumPy's).
    temporary_reads: tuple[frozenset[int], ...] = ()
    output_reads: tuple[frozenset[int], ...] = ()


def double(value: float) -> str:
    """The literal of a double in every dialect: it reads back as the same double, and is never an
    integer (`2.0`, `0.5`, `1e+16`), so no target divides integers."""
    text = repr(float(value))
    return text if any(c in text for c in ".en") else text + ".0"


class Dialect:
    """The meaning-preserving layer every dialect inherits (mixed in before SymPy's printer); it
    is an `arithmetic.Printer` (`read`, `literal`, `with_placeholders`)."""

    #: DCML builtin name → target function (filled per dialect by `_table`).
    functions: ClassVar[dict[str, str]] = {}
    #: Builtins the dialect prints as an expression of its own (a `_print_<SymPy class>` method)
    #: instead of a call through `functions`.
    inline: ClassVar[frozenset[str]] = frozenset()

    def __init__(self, names: Mapping[str, str], temporary: Callable[[int], str]) -> None:
        super().__init__({"strict": True, **self.extra_settings()})
        self._names = names
        self._temporary = temporary
        self._placeholders: list[str] = []
        self.helpers: set[str] = set()

    def extra_settings(self) -> dict:
        return {}

    # -- names -------------------------------------------------------------------------------
    def read(self, name: str) -> str:
        """How the target reads model name `name` (from the table the code generator gave)."""
        return self._names[name]

    def _print_Symbol(self, expr) -> str:
        if expr.name.startswith(PLACEHOLDER):
            return self._placeholders[int(expr.name[len(PLACEHOLDER) :])]
        if expr.name.startswith(_TEMP_PREFIX):
            return self._temporary(int(expr.name[len(_TEMP_PREFIX) :]))
        return self.read(expr.name)

    def with_placeholders(self, texts: list[str], expr) -> str:
        """`expr` (a call over placeholder symbols) printed with placeholder i standing for the
        already printed `texts[i]`."""
        saved, self._placeholders = self._placeholders, texts
        try:
            return self.doprint(expr)
        finally:
            self._placeholders = saved

    def parenthesize(self, item, level, strict=False) -> str:
        # Numbers print as plain double literals, which need no parentheses unless negative.
        if item.is_Number and not item.is_negative:
            return self._print(item)
        return super().parenthesize(item, level, strict)

    # -- numbers: always doubles that read back exactly ----------------------------------------
    #: The dialect's infinity and NaN: a constant SymPy folds in a derived expression can overflow
    #: (a Jacobian of `atan2(x, 1e300 * u)` holds (1e300 * u)^2), as the same double arithmetic
    #: would at run time; printed as `inf`, it was a name the target does not know.
    infinity: ClassVar[str] = "HUGE_VAL"  # <math.h>, <cmath>
    not_a_number: ClassVar[str] = "NAN"

    def literal(self, value: float) -> str:
        if math.isinf(value):
            return self.infinity if value > 0 else f"(-{self.infinity})"
        if math.isnan(value):
            return self.not_a_number
        return double(value)

    def _print_Integer(self, expr) -> str:
        return self.literal(int(expr))

    def _print_Infinity(self, expr) -> str:
        return self.literal(math.inf)

    def _print_NegativeInfinity(self, expr) -> str:
        return self.literal(-math.inf)

    def _print_NaN(self, expr) -> str:
        return self.literal(math.nan)

    _print_Zero = _print_One = _print_NegativeOne = _print_Integer

    def _print_Rational(self, expr) -> str:
        return self.literal(int(expr.p) / int(expr.q))

    _print_Half = _print_Rational

    def _print_Float(self, expr) -> str:
        return self.literal(float(expr))

    def _print_Pi(self, expr) -> str:
        return self.literal(float(sympy.pi))

    def _print_Exp1(self, expr) -> str:
        return self.literal(float(sympy.E))

    # -- powers --------------------------------------------------------------------------------
    def _print_Pow(self, expr, rational=False) -> str:
        base, exp = expr.args
        b = self.parenthesize(base, PRECEDENCE["Pow"])
        if exp.is_Integer and 1 <= abs(int(exp)) <= _PRODUCT_POWERS:
            product = "*".join([b] * abs(int(exp)))
            return f"({product})" if exp > 0 else f"(1.0/{product if int(exp) == -1 else f'({product})'})"
        if exp == sympy.S.Half:
            return self.call("sqrt", self._print(base))
        if exp == -sympy.S.Half:
            return f"(1.0/{self.call('sqrt', self._print(base))})"
        return self.power(base, exp)

    def power(self, base, exp) -> str:
        return self.call("pow", self._print(base), self._print(exp))

    def call(self, function: str, *args: str) -> str:
        return f"{self.functions[function]}({', '.join(args)})"

    def _print_function(self, expr) -> str:
        return self.call(BUILTIN_OF[type(expr)], *(self._print(a) for a in expr.args))

    #: The target's C `fmod` (the projection's wrap: `functions.wrap`).
    fmod: ClassVar[str] = "fmod"

    def _print_Fmod(self, expr) -> str:
        return f"{self.fmod}({', '.join(self._print(a) for a in expr.args)})"


def _install(cls: type[Dialect]) -> type[Dialect]:
    """Route the SymPy class of each builtin printed through the table to `_print_function`,
    overriding SymPy's own printing of it."""
    for function, name in BUILTIN_OF.items():
        if name not in cls.inline:
            setattr(cls, f"_print_{function.__name__}", Dialect._print_function)
    return cls


#: C's names of the builtins whose C function has another name; the others are C's, as is.
_C_LIBRARY = {"abs": "fabs", "min": "fmin", "max": "fmax"}


def _table(prefix: str, inline: frozenset[str] = frozenset(), **special: str) -> dict[str, str]:
    """Target function per builtin (except the `inline` ones): `prefix` + C's name by default;
    `special` entries verbatim."""
    unknown = set(special) - set(BUILTINS)
    if unknown:
        raise ValueError(f"not builtins: {sorted(unknown)}")
    return {name: special.get(name, prefix + _C_LIBRARY.get(name, name)) for name in BUILTINS if name not in inline}


_SIGN = frozenset(["sign"])


class _HelperCalls(Dialect):
    """C and C++: `sign` and the step print as calls to small helper functions, which the emitter
    writes once per file (`helpers` records the ones used), named `helper_prefix` + sign/step."""

    helper_prefix: ClassVar[str] = ""

    def extra_settings(self) -> dict:
        return {"math_macros": {}}

    def _helper_call(self, name: str, expr) -> str:
        name = self.helper_prefix + name
        self.helpers.add(name)
        return f"{name}({self._print(expr.args[0])})"

    def _print_Sign(self, expr) -> str:
        return self._helper_call("sign", expr)

    def _print_Step(self, expr) -> str:
        return self._helper_call("step", expr)


class CPrinter(_HelperCalls, C99CodePrinter):
    inline = _SIGN
    functions = _table("", inline)
    helper_prefix = "dcml_"  # C has no namespaces


class CppPrinter(_HelperCalls, CXX17CodePrinter):
    inline = _SIGN
    functions = _table("std::", inline)
    fmod = "std::fmod"


class JavaPrinter(Dialect, C99CodePrinter):
    """Java shares C's expression syntax; only the library differs (java.lang.Math, as in the
    paper's Listing 3)."""

    infinity = "Double.POSITIVE_INFINITY"
    not_a_number = "Double.NaN"
    functions = _table(
        "java.lang.Math.",
        abs="java.lang.Math.abs",
        max="java.lang.Math.max",
        min="java.lang.Math.min",
        sign="java.lang.Math.signum",
    )

    def extra_settings(self) -> dict:
        return {"math_macros": {}}

    def _print_Step(self, expr) -> str:
        return f"(0.5*(1.0 + {self.call('sign', self._print(expr.args[0]))}))"

    def _print_Fmod(self, expr) -> str:
        # Java's % on doubles is C's fmod (truncated, exact); java.lang.Math has no fmod.
        a, b = (self._print(x) for x in expr.args)
        return f"({_operand(a)} % {_operand(b)})"


class PythonPrinter(Dialect, PythonCodePrinter):
    """Scalar Python on `math`. Non-integer powers use math.pow: `**` on a negative float would
    silently give a complex number."""

    inline = _SIGN
    functions = _table("math.", inline, abs="abs", max="max", min="min")
    fmod = "math.fmod"  # not %, which floors
    infinity, not_a_number = "math.inf", "math.nan"

    def power(self, base, exp) -> str:
        if exp.is_Integer:
            return f"{self.parenthesize(base, PRECEDENCE['Pow'])}**{int(exp)}"
        return super().power(base, exp)

    # Conditional expressions, not bool arithmetic: they give floats, also for NumPy scalars.
    def _print_Sign(self, expr) -> str:
        x = self.parenthesize(expr.args[0], PRECEDENCE["Relational"])
        return f"(1.0 if {x} > 0.0 else -1.0 if {x} < 0.0 else 0.0)"

    def _print_Step(self, expr) -> str:
        x = self.parenthesize(expr.args[0], PRECEDENCE["Relational"])
        return f"(1.0 if {x} > 0.0 else 0.0 if {x} < 0.0 else 0.5)"


class NumpyPrinter(Dialect, NumPyPrinter):
    """Element-wise NumPy (the batched path), imported as `np`."""

    infinity, not_a_number = "np.inf", "np.nan"
    functions = _table(
        "np.",
        asin="np.arcsin",
        acos="np.arccos",
        atan="np.arctan",
        atan2="np.arctan2",
        abs="np.abs",
        max="np.maximum",
        min="np.minimum",
        pow="np.power",
    )
    fmod = "np.fmod"

    def power(self, base, exp) -> str:
        if exp.is_Integer:
            return f"{self.parenthesize(base, PRECEDENCE['Pow'])}**{int(exp)}"
        return super().power(base, exp)

    def _print_Step(self, expr) -> str:
        return f"np.heaviside({self._print(expr.args[0])}, 0.5)"


class CasadiPrinter(PythonPrinter):
    """CasADi's symbolic expressions (SX), imported as `ca`: Python's operators, CasADi's functions
    (`ca.sign(0) = 0`, `ca.heaviside(0) = 1/2`, `ca.fmod` truncated as C's)."""

    inline: ClassVar[frozenset[str]] = frozenset()
    functions = _table("ca.", pow="ca.power")
    fmod = "ca.fmod"
    infinity, not_a_number = "ca.inf", 'float("nan")'  # CasADi has no nan

    def _print_Step(self, expr) -> str:
        return f"ca.heaviside({self._print(expr.args[0])})"


def _operand(text: str) -> str:
    """`text` as an operand of a binary operator: parenthesized unless a name, an element or an
    unsigned number."""
    return text if re.fullmatch(r"[\w.\[\]]+", text) else f"({text})"


for _cls in (CPrinter, CppPrinter, JavaPrinter, PythonPrinter, NumpyPrinter, CasadiPrinter):
    _install(_cls)

DIALECTS: dict[str, type[Dialect]] = {
    "c": CPrinter,
    "cpp": CppPrinter,
    "java": JavaPrinter,
    "python": PythonPrinter,
    "numpy": NumpyPrinter,
    "casadi": CasadiPrinter,
}


def render(kernel: Kernel, dialect: str, names: Mapping[str, str], temporary: Callable[[int], str]) -> Code:
    """Print `kernel` (optimized: see `optimize`) in `dialect`. `names` maps every model name the
    kernel reads to its target expression; `temporary(i)` names temporary i."""
    plan = kernel.plan()
    printer = DIALECTS[dialect](names, temporary)
    # Interpreted: a division instead of a multiplication by a reciprocal saves an operation (for
    # NumPy, where 1/d is not a scalar only); compiled: the reciprocal of a denominator known
    # early is off the critical path (see schedule.peephole).
    divide = {"python": NUMBER, "numpy": STATE}.get(dialect)
    with deep_recursion():
        temporaries, outputs, operations = write(plan, printer, temporary, divide)
    temporary_reads, output_reads = plan.reads()
    return Code(
        tuple(temporaries),
        tuple(outputs),
        kernel.nonzero,
        plan.uses,
        frozenset(printer.helpers),
        tuple(operations),
        kernel.indices,
        kernel.cols,
        temporary_reads,
        output_reads,
    )
