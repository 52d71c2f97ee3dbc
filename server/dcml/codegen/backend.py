"""The contract between `dcml.codegen` and the backend of one target.

A backend is a subclass of `Backend`, instantiated once as `BACKEND` in the module named after its
target (`dcml.codegen.java` for `java`; `dcml.codegen.targets` lists the targets). `generate`
uses nothing else of it:

- `dialect`: the printing dialect of its expressions (`dcml.symbolic.DIALECTS`);
- `model_reserved` and `scope_reserved(ident)`: the names a model's identifier, and the names of
  its declarations inside the model's scope, must not take (they are mangled instead);
- `diagnostics(model)` and `document_diagnostics(models)`: DCML601, the names of a model (or of
  models generated together) that the target cannot use and that mangling cannot fix;
- `kernels`: how the target prints each kernel of the registry (`dcml.codegen.kernels.KERNELS`),
  keyed by kernel name. A subclass that misses a kernel, or prints one the registry does not
  have, is refused when it is defined: adding a kernel to the registry tells every backend;
- `steps`: the same for the discrete-time steps of `kernels.STEPS` (an entry per step: its
  signature, …); `stepped(unit)` gives each step's program (`dcml.codegen.steps`) to print;
- `emit(units, ctx)`: the files, {relative path: text}, printing every kernel of each unit in the
  registry's order (`printed(unit)` walks them).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, ClassVar, Generic, TypeVar

from ..language.diagnostics import Diagnostic
from ..language.model import Model
from . import kernels as registry
from .kernels import KernelSpec, StepSpec
from .naming import Reserved

if TYPE_CHECKING:
    from ..symbolic import Code
    from .emitter import Generation, Unit
    from .steps import Program

#: What a backend knows about printing one kernel (a signature, the array written, …).
P = TypeVar("P")


class Backend(ABC, Generic[P]):
    #: The target's name, as `dcml.codegen.targets` lists it.
    name: ClassVar[str]
    dialect: ClassVar[str]
    model_reserved: ClassVar[frozenset[str] | Reserved]
    kernels: ClassVar[Mapping[str, P]]  # type: ignore[misc]
    steps: ClassVar[Mapping[str, object]]

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        _refuse(cls, "kernels", [spec.name for spec in registry.KERNELS], cls.kernels)
        _refuse(cls, "steps", [spec.name for spec in registry.STEPS], getattr(cls, "steps", {}))

    def scope_reserved(self, ident: str) -> frozenset[str] | Reserved:
        """Names a declaration may not take inside the model whose identifier is `ident`."""
        return self.model_reserved

    def diagnostics(self, model: Model) -> list[Diagnostic]:
        return []

    def document_diagnostics(self, models: list[Model]) -> list[Diagnostic]:
        return []

    @abstractmethod
    def emit(self, units: list[Unit], ctx: Generation) -> dict[str, str]: ...

    def printed(self, unit: Unit, access: Mapping[str, str]) -> Iterator[tuple[KernelSpec, P, Code]]:
        """Every kernel of the registry, in its order: (spec, this backend's entry, the code
        printed with `access`)."""
        for spec in registry.KERNELS:
            yield spec, self.kernels[spec.name], unit.code(spec.name, access)

    def stepped(self, unit: Unit) -> Iterator[tuple[StepSpec, object, Program]]:
        """Every discrete-time step of the registry, in its order: (spec, this backend's entry,
        the program of its stages for this model)."""
        from .steps import program

        algebraic, periodic = bool(unit.system.algebraic), any(unit.periodic)
        for spec in registry.STEPS:
            yield spec, self.steps[spec.name], program(spec, algebraic, periodic)


def _refuse(cls: type, table: str, names: list[str], entries: Mapping[str, object]) -> None:
    """A backend whose `table` misses a registered name, or has one the registry does not, is refused."""
    missing = [k for k in names if k not in entries]
    unknown = sorted(set(entries) - set(names))
    if missing or unknown:
        which = "KERNELS" if table == "kernels" else "STEPS"
        raise TypeError(
            f"backend {cls.__name__} must print exactly the {table} of dcml.codegen.kernels.{which}: "
            + "; ".join(
                part
                for part in (
                    f"add {', '.join(missing)} to its `{table}`" if missing else "",
                    f"remove {', '.join(unknown)}" if unknown else "",
                )
                if part
            )
        )
