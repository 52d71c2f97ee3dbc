"""The code-generation targets: the one list every part of DCML reads.

The CLI's `--target` choices, the language server's settings, commands and code lenses read it
from here, and a test keeps the editors' copies (VS Code's settings enum, Neovim's and Emacs's
target lists) equal to it. This module imports nothing heavy (no SymPy): the language server and
`dcml-check` read it without the code generators installed. The backend of a target is imported
only when code is generated for it (`dcml.codegen.backend`).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Target:
    #: What the user types (`--target cpp`) and the backend module's name (`dcml.codegen.cpp`).
    name: str
    #: How the user interface names the language ("Generate C++").
    title: str
    #: Optional files beside the target's (`--with ompl`, `--with tracking`), each a module
    #: `dcml.codegen.<target>_<adapter>`.
    adapters: tuple[str, ...] = ()


#: In the order every list shows them (the first is the language server's default preview).
ALL_TARGETS: tuple[Target, ...] = (
    Target("java", "Java"),
    Target("python", "Python", adapters=("tracking",)),
    Target("c", "C", adapters=("tracking",)),
    Target("cpp", "C++", adapters=("ompl", "tracking")),
    Target("casadi", "CasADi"),
)
TARGETS: tuple[str, ...] = tuple(t.name for t in ALL_TARGETS)
TITLES: dict[str, str] = {t.name: t.title for t in ALL_TARGETS}
#: Targets that are packages built above code generation (`fmu`: `dcml.fmu`, an FMU per model): `dcml
#: generate --target` offers them; `all`, the server and the editors list the code targets only.
PACKAGED: tuple[str, ...] = ("fmu",)
#: Every adapter, with the targets that have it (`dcml generate --with`'s choices).
ADAPTERS: dict[str, tuple[str, ...]] = {
    a: tuple(t.name for t in ALL_TARGETS if a in t.adapters)
    for a in sorted({a for t in ALL_TARGETS for a in t.adapters})
}
