"""The integration methods, one table: each method's name, whether its step is fixed, the SciPy
solver that has it, its code in the native runtime (`runtime/dcml_sim.c`'s METHOD_* constants are
written from this table), and the generated step kernel (`dcml.codegen.kernels.STEPS`) a fixed
method runs. `simulate` takes the names as written here, `propagate` the fixed ones in lower case."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Method:
    name: str
    #: fixed step (the output step) or adaptive (tolerances)
    fixed: bool
    #: `scipy.integrate.solve_ivp`'s name for it, when SciPy has it
    scipy: str | None
    #: its code in the native runtime (`dcml_sim_t.method`, `dcml_step_rows`), when the runtime has it
    native: int | None
    #: the generated step kernel a fixed method is (`step_rk4`), else None
    kernel: str | None
    #: whether `simulate` offers it (Euler is `propagate`'s only)
    simulate: bool = True
    #: an implicit solver, which gets the generated Jacobian
    implicit: bool = False


METHODS: tuple[Method, ...] = (
    Method("RK45", False, "RK45", 0, None),  # Dormand–Prince 5(4), SciPy's step control and dense output
    Method("DOP853", False, "DOP853", 3, None),  # Hairer's DOP853 8(5,3), SciPy's step control and dense output
    Method("LSODA", False, "LSODA", None, None, implicit=True),
    Method("Radau", False, "Radau", None, None, implicit=True),
    Method("BDF", False, "BDF", None, None, implicit=True),
    Method("RK23", False, "RK23", None, None),
    Method("RK4", True, None, 1, "step_rk4"),
    Method("Euler", True, None, 2, "step_euler", simulate=False),
)

BY_NAME = {m.name: m for m in METHODS}

#: What each entry point offers, in the table's order.
SIMULATE = tuple(m.name for m in METHODS if m.simulate)
SCIPY = tuple(m.name for m in METHODS if m.simulate and m.scipy)
NATIVE = tuple(m.name for m in METHODS if m.simulate and m.native is not None)
BATCH = tuple(m.name.lower() for m in METHODS if m.fixed)


def batch(name: str) -> Method:
    """`propagate`'s method `name` ("rk4", "euler"); KeyError if it has none such."""
    found = next((m for m in METHODS if m.fixed and m.name.lower() == name), None)
    if found is None:
        raise KeyError(name)
    return found


def defines() -> str:
    """The native runtime's METHOD_<NAME> constants (C preprocessor lines)."""
    return "\n".join(f"#define METHOD_{m.name.upper()} {m.native}" for m in METHODS if m.native is not None)
