"""The registry of kernels: the functions of a model that every target generates.

A kernel is computed once by the symbolic layer (`System.kernel(name)`) and printed by every
backend in the order of `KERNELS`. Its layout says where output slot k goes, the same way for
every target: `Kernel.indices[k]` is a position in a vector of the configurations (VECTOR), a
row-major position in a matrix with a row per configuration and `Kernel.cols` columns (MATRIX),
or the index in y of a configuration recomputed in place (STATE: an algebraic one, or a periodic
one wrapped into its range; the differential ones come last, so that every input is read before
an in-place write). See the package
docstring, "Adding a kernel or a target".

`STEPS` are the discrete-time steps, y⁺ = Φ(y, u; p, h): composite kernels computed from the
symbolic ones by explicit Runge-Kutta stages. A step is registered once, by its Butcher tableau;
`dcml.codegen.steps` turns the tableau into one program of vector and matrix operations (the
stages, their exact sensitivities by the chain rule through the stages, the projection), and every
backend prints that program (`dcml.codegen.step_print`), so no target has a copy of the algorithm.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from fractions import Fraction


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
    KernelSpec(
        "jac_project",
        "dP/dy of the projected state, n x n: identity rows where the projection leaves y alone; a wrap counts 1",
        Layout.MATRIX,
    ),
)


@dataclass(frozen=True)
class StepSpec:
    """An explicit Runge-Kutta step: stage i is evaluated at y + h Σ_j a[i][j] k_j, and
    y⁺ = project(y + h Σ_i b[i] k_i)."""

    #: The generated function's name where the target uses snake case (`step_rk4`).
    name: str
    meaning: str
    a: tuple[tuple[Fraction, ...], ...]
    b: tuple[Fraction, ...]


_HALF = Fraction(1, 2)
STEPS: tuple[StepSpec, ...] = (
    StepSpec("step_euler", "one explicit Euler step", ((),), (Fraction(1),)),
    StepSpec(
        "step_rk4",
        "one classical fourth-order Runge-Kutta step",
        ((), (_HALF,), (Fraction(0), _HALF), (Fraction(0), Fraction(0), Fraction(1))),
        (Fraction(1, 6), Fraction(1, 3), Fraction(1, 3), Fraction(1, 6)),
    ),
)
