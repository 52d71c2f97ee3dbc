"""The registry of kernels: the functions of a model that every target generates.

A kernel is computed once by the symbolic layer (`System.kernel(name)`) and printed by every
backend in the order of `KERNELS`. Its layout says where output slot k goes, the same way for
every target: `Kernel.indices[k]` is a position in a vector of the configurations (VECTOR), a
row-major position in a matrix with a row per configuration and `Kernel.cols` columns (MATRIX),
or the index in y of a configuration recomputed in place (STATE: an algebraic one, or a periodic
one wrapped into its range; the differential ones come last, so that every input is read before
an in-place write). See the package
docstring, "Adding a kernel or a target".
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class Layout(StrEnum):
    VECTOR = "vector"
    MATRIX = "matrix"
    STATE = "state"


@dataclass(frozen=True)
class KernelSpec:
    #: The symbolic system's kernel, and the part of generated names that is the same everywhere.
    name: str
    #: What it computes, in a few words.
    meaning: str
    layout: Layout


KERNELS: tuple[KernelSpec, ...] = (
    KernelSpec("rhs", "f(y, u; p) over the whole configuration vector", Layout.VECTOR),
    KernelSpec("jac_x", "df/dy, a column per configuration", Layout.MATRIX),
    KernelSpec("jac_u", "df/du, a column per action", Layout.MATRIX),
    KernelSpec(
        "project",
        "the algebraic configurations of y, recomputed from the differential ones; the periodic ones wrapped",
        Layout.STATE,
    ),
)
