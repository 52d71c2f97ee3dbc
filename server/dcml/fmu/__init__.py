"""FMU export: a DCML model as a Functional Mock-up Unit (FMI 3.0 or 2.0, Model Exchange and
Co-Simulation) that any FMI tool simulates (the README's "FMU export" section).

    import dcml
    from dcml import fmu
    model = dcml.load("examples/bart.dcml").model("Bart")
    built = fmu.export(model, fmi=3, kinds=("me", "cs"))   # Fmu: .name ("Bart.fmu"), .data (the zip's bytes)
    fmu.write(built.data, "build/Bart.fmu")                 # atomically; never over a file dcml did not write

The archive holds `modelDescription.xml` (`model_description`, from the variable table of `variables`),
the binary for this platform built from the generated C with the system compiler (`fmu_build`), and
`sources/` (the same C, with FMI 3's `buildDescription.xml`) for other platforms. The configurations are
the continuous states (their derivatives the model's f; algebraic ones outputs computed from them; a
periodic one integrated unwrapped, its wrapped value an output), the actions inputs, the parameters
tunable; the directional derivatives come from the generated Jacobians and the model structure from
their sparsity. Co-Simulation integrates with the native runtime's Dormand–Prince 5(4) or the generated
RK4 step, the inputs held over each communication step. A model that cannot be exported raises
`ExportError` with the reason.
"""

from __future__ import annotations

import hashlib
import uuid
from collections.abc import Sequence
from dataclasses import dataclass

from .. import __version__
from ..codegen.doc_text import lines
from ..language.model import Model
from .fmu_build import WriteRefused, archive, compile_library, platform_folder, write
from .variables import ExportError

KINDS = ("me", "cs")
VERSIONS = (3, 2)


@dataclass(frozen=True)
class Fmu:
    name: str  # <modelIdentifier>.fmu
    data: bytes
    model_description: str


def export(model: Model, *, fmi: int = 3, kinds: Sequence[str] = KINDS, command: list[str] | None = None) -> Fmu:
    """`model` as an FMU of FMI version `fmi` (3 or 2) with the interfaces `kinds` ("me", "cs");
    ExportError when it cannot be (the message says why and what to change)."""
    from ..codegen import GenerationError, c_library
    from ..codegen.emitter import system_of
    from ..symbolic import SymbolicError
    from . import fmu_sources, model_description, variables

    if fmi not in VERSIONS:
        raise ValueError(f"fmi={fmi!r}: give 3 or 2")
    kinds = tuple(k for k in KINDS if k in kinds)
    if not kinds:
        raise ValueError("kinds: give one or both of 'me', 'cs'")
    if model.has_errors:
        raise ExportError(f"model `{model.name}` has errors; fix them before exporting it")
    try:
        system = system_of(model)
        lib = c_library(model)
    except GenerationError as e:
        reasons = "; ".join(d.message for d in e.diagnostics) or str(e)
        raise ExportError(
            f"model `{model.name}` cannot be generated for C, which the FMU is built from: {reasons}"
        ) from None
    except SymbolicError as e:
        raise ExportError(f"model `{model.name}`: {e}") from None
    table = variables.table(model, system, cs="cs" in kinds)
    folder, suffix = platform_folder(fmi)
    identifier = lib.prefix
    token = "{" + str(uuid.UUID(bytes=_digest(model, fmi, kinds)[:16])) + "}"
    names = {"configs": list(system.configs), "actions": list(system.actions), "params": list(system.params)}
    sources = fmu_sources.sources(
        lib, table, system, fmi=fmi, me="me" in kinds, cs="cs" in kinds, token=token, names=names
    )
    compiled = model_description.compiled(lib.source_name, fmi)
    doc = " ".join(lines(model.doc)) or f"Motion model {model.name}"
    xml = model_description.description(
        table,
        fmi=fmi,
        kinds=kinds,
        name=model.name,
        identifier=identifier,
        doc=doc,
        token=token,
        tool=f"dcml {__version__}",
        sources=compiled,
    )
    binary = compile_library(sources, compiled, command)
    entries = {"modelDescription.xml": xml.encode("utf-8"), f"binaries/{folder}/{identifier}{suffix}": binary}
    entries.update({f"sources/{name}": text.encode("utf-8") for name, text in sources.items()})
    if fmi == 3:
        entries["sources/buildDescription.xml"] = model_description.build_description(identifier, compiled).encode()
    return Fmu(f"{identifier}.fmu", archive(entries), xml)


def _digest(model: Model, fmi: int, kinds: tuple[str, ...]) -> bytes:
    """What the instantiation token (FMI 2's GUID) is made of: the model's text, the export's options and
    dcml's version, so that a binary and a model description of two exports never pass for one."""
    return hashlib.sha256("\0".join([model.text, str(fmi), ",".join(kinds), __version__]).encode()).digest()


__all__ = ["KINDS", "VERSIONS", "ExportError", "Fmu", "WriteRefused", "export", "write"]
