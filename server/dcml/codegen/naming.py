"""Identifiers in generated code: each target's reserved words, and deterministic mangling.

A DCML name that is a keyword of the target, or a name the generated code itself uses (`y`, `t`,
`math`, `std`, …), gets `_` appended until it is free; names are taken in declaration order, so
the result depends only on the model. Temporaries `t0, t1, …` skip every name already taken.
"""

from __future__ import annotations

import builtins
import keyword
import re
from collections.abc import Callable, Iterable

JAVA_KEYWORDS = frozenset(
    [
        "abstract",
        "assert",
        "boolean",
        "break",
        "byte",
        "case",
        "catch",
        "char",
        "class",
        "const",
        "continue",
        "default",
        "do",
        "double",
        "else",
        "enum",
        "extends",
        "final",
        "finally",
        "float",
        "for",
        "goto",
        "if",
        "implements",
        "import",
        "instanceof",
        "int",
        "interface",
        "long",
        "native",
        "new",
        "package",
        "private",
        "protected",
        "public",
        "return",
        "short",
        "static",
        "strictfp",
        "super",
        "switch",
        "synchronized",
        "this",
        "throw",
        "throws",
        "transient",
        "try",
        "void",
        "volatile",
        "while",
        "true",
        "false",
        "null",
        "_",
        "var",
        "yield",
        "record",
        "sealed",
        "permits",
        "module",
        "exports",
        "open",
        "opens",
        "requires",
        "transitive",
        "uses",
        "provides",
        "with",
        "to",
    ]
)

C_KEYWORDS = frozenset(
    [
        "auto",
        "break",
        "case",
        "char",
        "const",
        "continue",
        "default",
        "do",
        "double",
        "else",
        "enum",
        "extern",
        "float",
        "for",
        "goto",
        "if",
        "inline",
        "int",
        "long",
        "register",
        "restrict",
        "return",
        "short",
        "signed",
        "sizeof",
        "static",
        "struct",
        "switch",
        "typedef",
        "union",
        "unsigned",
        "void",
        "volatile",
        "while",
        "_Bool",
        "_Complex",
        "_Imaginary",
        "_Alignas",
        "_Alignof",
        "_Atomic",
        "_Generic",
        "_Noreturn",
        "_Static_assert",
        "_Thread_local",
        "bool",
        "true",
        "false",
        "alignas",
        "alignof",
        "static_assert",
        "thread_local",
        "typeof",
        "typeof_unqual",
        "constexpr",
        "nullptr",
    ]
)

CPP_KEYWORDS = frozenset(
    [
        "alignas",
        "alignof",
        "and",
        "and_eq",
        "asm",
        "auto",
        "bitand",
        "bitor",
        "bool",
        "break",
        "case",
        "catch",
        "char",
        "char8_t",
        "char16_t",
        "char32_t",
        "class",
        "compl",
        "concept",
        "const",
        "consteval",
        "constexpr",
        "constinit",
        "const_cast",
        "continue",
        "co_await",
        "co_return",
        "co_yield",
        "decltype",
        "default",
        "delete",
        "do",
        "double",
        "dynamic_cast",
        "else",
        "enum",
        "explicit",
        "export",
        "extern",
        "false",
        "float",
        "for",
        "friend",
        "goto",
        "if",
        "inline",
        "int",
        "long",
        "mutable",
        "namespace",
        "new",
        "noexcept",
        "not",
        "not_eq",
        "nullptr",
        "operator",
        "or",
        "or_eq",
        "private",
        "protected",
        "public",
        "register",
        "reinterpret_cast",
        "requires",
        "return",
        "short",
        "signed",
        "sizeof",
        "static",
        "static_assert",
        "static_cast",
        "struct",
        "switch",
        "template",
        "this",
        "thread_local",
        "throw",
        "true",
        "try",
        "typedef",
        "typeid",
        "typename",
        "union",
        "unsigned",
        "using",
        "virtual",
        "void",
        "volatile",
        "wchar_t",
        "while",
        "xor",
        "xor_eq",
        "final",
        "override",
        "import",
        "module",
    ]
)

PYTHON_KEYWORDS = frozenset(keyword.kwlist) | frozenset(keyword.softkwlist) | frozenset(dir(builtins))

#: Names from <math.h> / <cmath> (functions and macros) that a local variable must not hide.
C_MATH_NAMES = frozenset(
    [
        "sin",
        "cos",
        "tan",
        "asin",
        "acos",
        "atan",
        "atan2",
        "sinh",
        "cosh",
        "tanh",
        "exp",
        "log",
        "sqrt",
        "fabs",
        "pow",
        "hypot",
        "fmax",
        "fmin",
        "M_E",
        "M_LOG2E",
        "M_LOG10E",
        "M_LN2",
        "M_LN10",
        "M_PI",
        "M_PI_2",
        "M_PI_4",
        "M_1_PI",
        "M_2_PI",
        "M_2_SQRTPI",
        "M_SQRT2",
        "M_SQRT1_2",
        "HUGE_VAL",
        "HUGE_VALF",
        "HUGE_VALL",
        "INFINITY",
        "NAN",
        "FP_INFINITE",
        "FP_NAN",
        "FP_NORMAL",
        "FP_SUBNORMAL",
        "FP_ZERO",
        "FP_FAST_FMA",
        "FP_ILOGB0",
        "FP_ILOGBNAN",
        "MATH_ERRNO",
        "MATH_ERREXCEPT",
        "math_errhandling",
        "isfinite",
        "isinf",
        "isnan",
        "isnormal",
        "signbit",
        "fpclassify",
        "isgreater",
        "isgreaterequal",
        "isless",
        "islessequal",
        "islessgreater",
        "isunordered",
        "errno",
        "NULL",
        "offsetof",
        "size_t",
    ]
)

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def mangle(name: str, reserved: frozenset[str] | set[str] | Reserved, taken: set[str]) -> str:
    candidate = name
    while candidate in reserved or candidate in taken:
        candidate += "_"
    return candidate


class Namer:
    """Allocates collision-free identifiers in one scope."""

    def __init__(self, reserved: Iterable[str] | Reserved) -> None:
        self.reserved = reserved if isinstance(reserved, Reserved) else frozenset(reserved)
        self.taken: set[str] = set()
        self._temporaries: list[str] = []
        self._counter = 0

    def names(self, names: Iterable[str]) -> dict[str, str]:
        """Identifiers for `names` (in order): unchanged where free, mangled otherwise. Free names
        are claimed first, so a mangled `class` never takes a user's own `class_`."""
        names = list(names)
        result: dict[str, str] = {}
        for name in names:
            if name not in self.reserved and name not in self.taken:
                self.taken.add(name)
                result[name] = name
        for name in names:
            if name not in result:
                result[name] = mangle(name, self.reserved, self.taken)
                self.taken.add(result[name])
        return result

    def temporary(self, i: int) -> str:
        while len(self._temporaries) <= i:
            candidate = f"t{self._counter}"
            self._counter += 1
            if candidate not in self.reserved and candidate not in self.taken:
                self._temporaries.append(candidate)
        return self._temporaries[i]


def identifier(text: str, reserved: frozenset[str] | Reserved = frozenset()) -> str:
    """A valid identifier from arbitrary text (a file stem): other characters become `_`."""
    name = re.sub(r"[^A-Za-z0-9_]", "_", text) or "models"
    if name[0].isdigit():
        name = "m" + name
    return mangle(name, reserved, set())


def is_identifier(text: str) -> bool:
    return bool(_IDENTIFIER.match(text))


# -- names a target reserves by their shape ------------------------------------------------------
#: C and C++ reserve every name beginning with `__` or `_` and a capital letter (`__LINE__`,
#: `_Pragma`, `__func__`) for the compiler and its headers: no suffix makes them safe.
_C_RESERVED = re.compile(r"_[_A-Z]")
#: Python's special names (`__all__`, `__builtins__`, `__getattr__`, `__class__`); one more `_`
#: at the end makes an ordinary name (`__all___` ends in three underscores, not a letter and two).
_DUNDER = re.compile(r"__\w*[^_]__\Z")


def is_reserved_c(name: str) -> bool:
    return bool(_C_RESERVED.match(name))


class Reserved:
    """A set of reserved words plus a shape (a regular expression) every name of which is reserved."""

    def __init__(self, words: Iterable[str], shape: re.Pattern[str]) -> None:
        self.words = frozenset(words)
        self.shape = shape

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and (name in self.words or bool(self.shape.match(name)))

    def __or__(self, other: Iterable[str]) -> Reserved:
        return Reserved(self.words | frozenset(other), self.shape)


def python_reserved(words: Iterable[str]) -> Reserved:
    return Reserved(words, _DUNDER)


def c_family_diagnostics(model, target: str, language: str, *, file_scope_prefix: bool) -> list:
    """DCML601 for every name of `model` that C or C++ reserves by its shape, at the name: the
    model's name (with `file_scope_prefix`, C, also any name beginning with `_`: it starts the
    names of functions at file scope) and every declared name."""
    from ..language.diagnostics import Diagnostic

    found = []

    def refuse(what: str, name: str, span, why: str) -> None:
        message = f"{what} `{name}` cannot be used in {language}: {why}; rename it"
        found.append(Diagnostic.make("DCML601", message, model.absolute(span), target=target, name=name))

    shape = "names beginning with `__` or with `_` and a capital letter are reserved for the compiler"
    if is_reserved_c(model.name):
        refuse("model name", model.name, model.syntax.name_span, shape)
    elif file_scope_prefix and model.name.startswith("_"):
        refuse("model name", model.name, model.syntax.name_span, "it begins names at file scope, which reserves `_`")
    for decl in model.declarations:
        if is_reserved_c(decl.name):
            refuse(decl.kind.noun, decl.name, decl.span, shape)
    return found


def package_diagnostics(model, target: str, use: str, problems: Callable[[list[str]], list[tuple[str, str]]]) -> list:
    """DCML601 at the PACKAGE section for each (segment, why) that `problems` finds among the
    segments of the model's package: "package `a.b` cannot {use}: {why}"."""
    from ..language.diagnostics import Diagnostic

    section = model.package_section
    if section is None:
        return []
    span = model.absolute(section.span)
    return [
        Diagnostic.make(
            "DCML601",
            f"package `{section.package}` cannot {use}: {why}",
            span,
            target=target,
            segment=segment,
        )
        for segment, why in problems(section.package.split("."))
    ]
