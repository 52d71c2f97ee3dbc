"""The one description of a discrete-time step: a registered Butcher tableau (`kernels.STEPS`)
turned into a straight program of vector and matrix operations that every backend prints.

For stage i the program evaluates k_i = f(z_i, u) at z_i = y + h Σ_j a_ij k_j and, when
sensitivities are asked for, carries their derivatives forward by the chain rule through the
stages, with the generated Jacobians A = ∂f/∂y and B = ∂f/∂u at z_i:

    ∂z_i/∂y = I + h Σ_j a_ij ∂k_j/∂y        ∂k_i/∂y = A(z_i) ∂z_i/∂y
    ∂z_i/∂u =     h Σ_j a_ij ∂k_j/∂u        ∂k_i/∂u = A(z_i) ∂z_i/∂u + B(z_i)

then ŷ = y + h Σ_i b_i k_i (and its derivatives likewise) and y⁺ = project(ŷ), ∂y⁺/∂· =
P(ŷ) ∂ŷ/∂· with P the projection's Jacobian (`jac_project`). The actions are held constant over
the step. A wrap of a periodic configuration is a translation by a multiple of its period, so its
derivative is the identity almost everywhere (everywhere but on the wrap's seam): the
sensitivities are those of the unwrapped step, which is what a shooting method wants. Where the
model has no algebraic configuration, P is that identity and its product is left out.

Nothing here is target syntax: `step_print` renders the operations for each family of targets.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from fractions import Fraction

from .kernels import StepSpec


class Shape(StrEnum):
    VECTOR = "n"  # n
    STATE = "nn"  # n x n
    ACTION = "nm"  # n x m


@dataclass(frozen=True)
class Combine:
    """out = base + h Σ coef·term (base: a variable, `IDENTITY`, or None for zero)."""

    out: str
    base: str | None
    terms: tuple[tuple[str, Fraction], ...]
    shape: Shape
    sensitivity: bool


@dataclass(frozen=True)
class Call:
    """out = kernel(at, u; p), a kernel of the registry (`rhs`, `jac_x`, `jac_u`, `jac_project`)."""

    kernel: str
    at: str
    out: str
    shape: Shape
    sensitivity: bool


@dataclass(frozen=True)
class Product:
    """out = left · right (+ plus): left is n x n."""

    out: str
    left: str
    right: str
    plus: str | None
    shape: Shape
    sensitivity: bool


@dataclass(frozen=True)
class Project:
    """var = project(var), in place."""

    var: str
    sensitivity: bool = False


Operation = Combine | Call | Product | Project

#: Names of the program's inputs and results (a backend maps them to its own).
STATE_IN, IDENTITY = "y", "I"
NEXT, NEXT_DY, NEXT_DU = "y_next", "dy_dy", "dy_du"


@dataclass(frozen=True)
class Program:
    spec: StepSpec
    operations: tuple[Operation, ...]
    #: Every local variable the program writes, with its shape (results included), in first-write order.
    variables: tuple[tuple[str, Shape], ...]

    @property
    def locals(self) -> tuple[tuple[str, Shape], ...]:
        """The variables other than the three results."""
        return tuple(v for v in self.variables if v[0] not in (NEXT, NEXT_DY, NEXT_DU))


def program(spec: StepSpec, algebraic: bool, periodic: bool) -> Program:
    """The operations of step `spec` for a model with (or without) algebraic and periodic
    configurations (they decide whether the projection and its Jacobian are needed)."""
    ops: list[Operation] = []
    for i, row in enumerate(spec.a, start=1):
        terms = tuple((j, c) for j, c in enumerate(row, start=1) if c)
        k, dk_dy, dk_du = f"k{i}", f"dk{i}_dy", f"dk{i}_du"
        if not terms:  # the stage is evaluated at y itself: ∂z/∂y = I, ∂z/∂u = 0
            ops += [
                Call("rhs", STATE_IN, k, Shape.VECTOR, False),
                Call("jac_x", STATE_IN, dk_dy, Shape.STATE, True),
                Call("jac_u", STATE_IN, dk_du, Shape.ACTION, True),
            ]
            continue
        z, dz_dy, dz_du = f"z{i}", f"dz{i}_dy", f"dz{i}_du"
        ops += [
            Combine(z, STATE_IN, tuple((f"k{j}", c) for j, c in terms), Shape.VECTOR, False),
            Combine(dz_dy, IDENTITY, tuple((f"dk{j}_dy", c) for j, c in terms), Shape.STATE, True),
            Combine(dz_du, None, tuple((f"dk{j}_du", c) for j, c in terms), Shape.ACTION, True),
            Call("rhs", z, k, Shape.VECTOR, False),
            Call("jac_x", z, "A", Shape.STATE, True),
            Product(dk_dy, "A", dz_dy, None, Shape.STATE, True),
            Call("jac_u", z, dk_du, Shape.ACTION, True),
            Product(dk_du, "A", dz_du, dk_du, Shape.ACTION, True),
        ]
    weights = tuple((i, b) for i, b in enumerate(spec.b, start=1) if b)
    # With algebraic configurations the update's derivatives go through P(ŷ), so they are kept apart.
    dy, du = ("dyh_dy", "dyh_du") if algebraic else (NEXT_DY, NEXT_DU)
    ops += [
        Combine(NEXT, STATE_IN, tuple((f"k{i}", b) for i, b in weights), Shape.VECTOR, False),
        Combine(dy, IDENTITY, tuple((f"dk{i}_dy", b) for i, b in weights), Shape.STATE, True),
        Combine(du, None, tuple((f"dk{i}_du", b) for i, b in weights), Shape.ACTION, True),
    ]
    if algebraic:
        ops += [
            Call("jac_project", NEXT, "P", Shape.STATE, True),  # at ŷ, before the projection
            Product(NEXT_DY, "P", dy, None, Shape.STATE, True),
            Product(NEXT_DU, "P", du, None, Shape.ACTION, True),
        ]
    if algebraic or periodic:
        ops.append(Project(NEXT))
    variables: dict[str, Shape] = {}
    for op in ops:
        if not isinstance(op, Project):
            variables.setdefault(op.out, op.shape)
    return Program(spec, tuple(ops), tuple(variables.items()))


def fixed(spec: StepSpec) -> tuple[tuple[Operation, ...], dict[str, Fraction]]:
    """The operations of step `spec` for a caller that integrates along the step itself (no
    sensitivities, no projection: `simulate`'s fixed step), and the time offset of each stage's
    rate, by its name (`k2`: 1/2 for RK4), as a fraction of h."""
    operations = tuple(op for op in program(spec, False, False).operations if not op.sensitivity)
    offsets = {f"k{i}": sum(row, Fraction(0)) for i, row in enumerate(spec.a, start=1)}
    return operations, offsets


def rows_cols(shape: Shape, n: int, m: int) -> tuple[int, int]:
    """The size of a variable of `shape` (a vector is n x 1)."""
    return {Shape.VECTOR: (n, 1), Shape.STATE: (n, n), Shape.ACTION: (n, m)}[shape]
