"""Macro names the generated C and C++ code must not use as identifiers, read from the real headers.

A DCML name that is a macro where the generated code is compiled (`linux`, `EOF`, `M_PI`, …) would
be replaced by the preprocessor; those names are mangled like keywords. The tables below were
recorded from `gcc -dM -E` / `g++ -dM -E` in strict and GNU modes (GNU mode predefines `linux` and
`unix`) over the headers the generated code includes (C: <math.h>; C++: <array>, <cmath>,
<cstddef>, <initializer_list>, <iterator>, <stdexcept>) and, for C++, Boost.Odeint's header, which
a user includes beside it (its `BOOST_*` macros left out). Names beginning with `__` or `_` and a
capital letter are not listed: they are refused as a class (`naming.is_reserved_c`).

To record them again: `python -m dcml.codegen.macros > server/dcml/codegen/macros_table.py`
(a test compares the tables with the headers installed).
"""

from __future__ import annotations

import re
import subprocess
import sys

C_HEADERS = ("math.h",)
CPP_HEADERS = ("array", "cmath", "cstddef", "initializer_list", "iterator", "stdexcept", "boost/numeric/odeint.hpp")
_DEFINE = re.compile(r"#define ([A-Za-z_][A-Za-z0-9_]*)")
_RESERVED = re.compile(r"_[_A-Z]")


def defined(compiler: str, language: str, standard: str, headers: tuple[str, ...]) -> set[str]:
    """The macro names defined after including `headers` (predefined ones too)."""
    source = "".join(f"#include <{h}>\n" for h in headers)
    result = subprocess.run(
        [compiler, f"-std={standard}", "-dM", "-E", "-x", language, "-"],
        input=source,
        capture_output=True,
        text=True,
        check=True,
    )
    return {m.group(1) for m in map(_DEFINE.match, result.stdout.splitlines()) if m}


def recorded() -> tuple[frozenset[str], frozenset[str]]:
    """(C macros, C++ macros) as the installed compilers and headers define them, filtered as the
    tables are."""

    def keep(names: set[str]) -> frozenset[str]:
        return frozenset(n for n in names if not _RESERVED.match(n) and not n.startswith("BOOST_"))

    c = defined("gcc", "c", "c99", C_HEADERS) | defined("gcc", "c", "gnu17", C_HEADERS)
    cpp = defined("g++", "c++", "c++17", CPP_HEADERS) | defined("g++", "c++", "gnu++17", CPP_HEADERS)
    return keep(c), keep(cpp)


def _table(name: str, names: frozenset[str]) -> list[str]:
    out, line = [f"{name} = _words(", '    """'], ""
    for word in sorted(names):
        if len(line) + len(word) + 1 > 100:
            out.append(f"    {line.rstrip()}")
            line = ""
        line += word + " "
    out += [f"    {line.rstrip()}", '    """', ")"]
    return out


def render(c: frozenset[str], cpp: frozenset[str]) -> str:
    head = [
        '"""Recorded by `python -m dcml.codegen.macros` (see that module); do not edit by hand."""',
        "",
        "",
        "def _words(text: str) -> frozenset[str]:",
        "    return frozenset(text.split())",
        "",
        "",
    ]
    return "\n".join([*head, *_table("C_MACROS", c), "", *_table("CPP_MACROS", cpp), ""])


if __name__ == "__main__":
    sys.stdout.write(render(*recorded()))
