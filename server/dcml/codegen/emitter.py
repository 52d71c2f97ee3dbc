"""The shared emitter: what every backend needs from a model, computed the same way for all.

A backend describes its language (reserved words, how a model name is read inside a function,
how statements look); the emitter lowers each model once through the symbolic layer, names
everything deterministically, prints kernels, and builds the documentation text that every
target puts in its own comment syntax.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import PurePath
from typing import TYPE_CHECKING

from ..language.model import Model
from .doc_text import header, lines
from .naming import Namer

if TYPE_CHECKING:  # SymPy is imported only when code is generated, not for target diagnostics
    from ..symbolic import Code, System
    from .backend import Backend

#: Java package used when a model has no PACKAGE; C++ uses it as the namespace.
DEFAULT_PACKAGE = "dcml.generated"


def system_of(model: Model) -> System:
    """The symbolic system of a model: its "lowered" stage, kept once per model text for every
    layer (see `dcml.language.facts`)."""
    from ..symbolic import SymbolicError
    from ..symbolic.stages import lowered

    try:
        return lowered(model)
    except SymbolicError as e:
        raise blame(e, model) from None


def blame(error: Exception, model: Model) -> Exception:
    """Record on a symbolic error the model it came from (the first one to see it wins), so that
    the report points at that model and not at the document's first."""
    if getattr(error, "model", None) is None:
        error.model = model  # type: ignore[attr-defined]
    return error


@dataclass
class Unit:
    """One model as a backend sees it."""

    model: Model
    system: System
    #: The model's identifier in the target (class name, C prefix).
    ident: str
    #: DCML name → identifier inside the model's scope (fields, locals).
    names: dict[str, str]
    namer: Namer
    dialect: str
    _codes: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.system.configs)

    @property
    def m(self) -> int:
        return len(self.system.actions)

    @property
    def package(self) -> str:
        return self.model.package or DEFAULT_PACKAGE

    def code(self, kernel: str, access: Mapping[str, str], dialect: str | None = None) -> Code:
        """Kernel `kernel` printed with `access` (DCML name → how the target reads it)."""
        key = (kernel, dialect or self.dialect, tuple(sorted(access.items())))
        if key not in self._codes:
            from ..symbolic import SymbolicError, render

            k = self.system.kernel(kernel)
            try:
                self._codes[key] = render(k, dialect or self.dialect, access, self.namer.temporary)
            except SymbolicError as e:
                raise blame(e, self.model) from None
        return self._codes[key]

    def access(self, configs: Mapping[str, str] | None = None) -> dict[str, str]:
        """How a function reads each model name: the configurations as `configs` says (by default
        by their identifiers, like the actions, parameters and constants)."""
        s = self.system
        names = self.names
        access = dict(configs) if configs is not None else {c: names[c] for c in s.configs}
        access.update({n: names[n] for n in s.actions + s.params + tuple(c for c, _ in s.constants)})
        return access

    @cached_property
    def constants(self) -> tuple[tuple[str, str], ...]:
        """(identifier, double literal) of each named constant."""
        from ..symbolic.printing import double

        return tuple((self.names[name], double(value)) for name, value in self.system.constants)

    # -- values, limits, angles: what every target exposes as data -----------------------------
    @property
    def defaults(self) -> tuple[float | None, ...]:
        """Each parameter's default (PARAM order), None where it has none."""
        return self.model.param_defaults

    @property
    def unset(self) -> tuple[str, ...]:
        """The parameters without a default: a target refuses to compute before they are set."""
        return tuple(p for p, v in zip(self.system.params, self.defaults, strict=True) if v is None)

    @property
    def action_bounds(self) -> tuple[tuple[float, float], ...]:
        return self.model.action_bounds

    @property
    def param_bounds(self) -> tuple[tuple[float, float], ...]:
        """(lo, hi) per parameter, ±inf where unbounded."""
        inf = float("inf")
        return tuple((-inf, inf) if p.range is None else p.range for p in self.model.params)

    @property
    def config_bounds(self) -> tuple[tuple[float, float], ...]:
        """(lo, hi) per configuration, ±inf where unbounded; a periodic one's range ([-pi, pi)
        unless given), which the projection wraps into."""
        return self.model.config_bounds

    @property
    def periodic(self) -> tuple[bool, ...]:
        return tuple(c.periodic for c in self.model.configs)

    def unset_message(self) -> str:
        """The error of a target computing while parameters without a default were never set."""
        names = ", ".join(self.unset)
        if len(self.unset) == 1:
            return f"parameter {names} has no default and was never set"
        return f"parameters {names} have no default and were never set"

    def describe(self) -> list[str]:
        """The documentation every target attaches to the model, as plain lines."""
        model, system = self.model, self.system
        docs = {d.name: d.doc for d in model.declarations}
        out = lines(model.doc) or [f"Motion model {model.name}."]
        out += [
            "",
            f"Model `{model.name}`: {self.n} configurations, {self.m} actions, {len(system.params)} parameters.",
        ]

        def listing(title: str, names: tuple[str, ...], label: Callable[[int, str], str]) -> None:
            if not names:
                return
            out.append("")
            out.append(title)
            for i, name in enumerate(names):
                doc = docs.get(name)
                text = lines(doc)
                out.append(f"  {label(i, name)}" + (f" -- {text[0]}" if text else ""))
                out.extend(f"      {t}" for t in text[1:])

        algebraic = set(system.algebraic)
        configs, actions, params = model.configs, model.actions, model.params
        listing(
            "Configuration vector y (f is over all of it):",
            system.configs,
            lambda i, c: f"y[{i}] {c}" + _notes(("algebraic" if i in algebraic else None, *_values(configs[i]))),
        )
        listing("Actions u, in this order:", system.actions, lambda i, a: f"u[{i}] {a}" + _notes(_values(actions[i])))
        listing("Parameters p, in this order:", system.params, lambda i, p: f"p[{i}] {p}" + _notes(_values(params[i])))
        values = dict(system.constants)
        literals = dict(zip(values, (literal for _, literal in self.constants), strict=True))
        listing("Constants:", tuple(values), lambda i, c: f"{c} = {literals[c]}")
        return out


def _values(decl) -> tuple[str | None, ...]:
    """What a declaration says about its values, for the documentation: its default, whether it
    is periodic, its interval (`[lo, hi]`, or `[lo, hi)` where the value wraps)."""
    from ..symbolic.printing import double

    default = f"default {double(decl.default_value)}" if decl.default_value is not None else None
    found = decl.range
    if found is None:
        return (default, "periodic" if decl.periodic else None)
    lo, hi = (double(v) for v in found)
    interval = f"in [{lo}, {hi}{')' if decl.periodic else ']'}"
    return (default, f"periodic {interval}" if decl.periodic else interval)


def _notes(notes) -> str:
    found = [n for n in notes if n]
    return f" ({', '.join(found)})" if found else ""


@dataclass(frozen=True)
class Generation:
    """What the files of one generation share: the text they are generated from (its digest goes
    into the marker header) and its file name."""

    text: str
    source: str | None

    @cached_property
    def digest(self) -> str:
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()[:16]

    @property
    def header(self) -> str:
        return header(self.source, self.digest)

    def stem(self, units: list[Unit]) -> str:
        """The base name of per-document files: the source file's stem, else the first model's name."""
        if self.source:
            return PurePath(self.source).stem
        return units[0].model.name if units else "models"

    @property
    def shared_header(self) -> str:
        """For files shared by several documents (Java's interface)."""
        return header(None, None)


def build_units(models: list[Model], backend: Backend) -> list[Unit]:
    """Name every model (document scope) and its declarations (model scope) for `backend`."""
    idents = Namer(backend.model_reserved).names(m.name for m in models)
    units = []
    for model in models:
        system = system_of(model)
        ident = idents[model.name]
        namer = Namer(backend.scope_reserved(ident))
        declared = system.configs + system.actions + system.params + tuple(c for c, _ in system.constants)
        units.append(Unit(model, system, ident, namer.names(declared), namer, backend.dialect))
    return units


def statements(code: Code, temporary: str, output: Callable[[int, str], str], zeros: bool = True) -> list[str]:
    """Temporaries, then one statement per output slot (identically zero ones only if `zeros`)."""
    out = [temporary.format(name=name, expr=expr) for name, expr in code.temporaries]
    out += [output(i, expr) for i, (expr, nz) in enumerate(zip(code.outputs, code.nonzero, strict=True)) if nz or zeros]
    return out


def into(array: str, code: Code) -> Callable[[int, str], str]:
    """The statement that stores output k at its place in a flat `array` (`Code.indices`: the
    vector's or the row-major matrix's position, or the state index of an algebraic configuration)."""
    return lambda k, e: f"{array}[{code.indices[k]}] = {e};"


def indent(block: list[str], level: int = 1, width: int = 4) -> list[str]:
    pad = " " * (width * level)
    return [pad + line if line else "" for line in block]
