"""A model's FMI variables: what each configuration, action and parameter becomes in an FMU, its value
reference, start, limits and description, and the model structure's dependencies from the sparsity of
the generated Jacobians. One table for FMI 3 and FMI 2 (`model_description` writes either).

Value references (the C runtime's VR_* in `dcml_fmu_model.h` are these numbers):

    0                       time (FMI 3's independent variable; FMI 2 lists none)
    VR_Y + i                configuration i: a continuous state (differential) or an output computed
                            from the states (algebraic); every configuration is an output
    VR_DER + i              der(configuration i), for the differential ones: f_i
    VR_WRAP + i             `<name>.wrapped`, a periodic differential configuration wrapped into its range
                            (the state itself is integrated unwrapped, so that it stays continuous)
    VR_U + k                action k: a continuous input, its limits as min/max
    VR_P + j                parameter j: tunable, its default the start, its limits min/max
    VR_CS + 0..3            Co-Simulation only: cs.solver, cs.rtol, cs.atol, cs.step
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..codegen.doc_text import lines
from ..language.model import Model

#: The Co-Simulation settings: name, FMI type, start, (min, max), description.
CS_RTOL, CS_ATOL = 1e-8, 1e-10  # `dcml simulate`'s defaults
CS_SETTINGS = (
    (
        "cs.solver",
        "Int32",
        1,
        (1, 2),
        "Co-Simulation's integrator: 1 Dormand-Prince 5(4) with step control (dcml's native runtime), "
        "2 fixed-step RK4; the actions are held over each communication step",
    ),
    (
        "cs.rtol",
        "Float64",
        CS_RTOL,
        None,
        "Co-Simulation with cs.solver = 1: the relative tolerance, unless the importer gives one "
        "(fmi3EnterInitializationMode, fmi2SetupExperiment)",
    ),
    ("cs.atol", "Float64", CS_ATOL, None, "Co-Simulation with cs.solver = 1: the absolute tolerance"),
    (
        "cs.step",
        "Float64",
        0.0,
        None,
        "Co-Simulation with cs.solver = 2: the largest RK4 step (0: one step per communication step)",
    ),
)
#: Names an FMU gives variables of its own; a model declaring one is refused.
RESERVED = frozenset({"time"})


class ExportError(Exception):
    """The model cannot be exported as an FMU; the message says why and what to change."""


@dataclass(frozen=True)
class Variable:
    name: str
    vr: int
    causality: str  # independent, output, local, input, parameter
    variability: str  # continuous, tunable, fixed
    description: str
    type: str = "Float64"  # or Int32
    initial: str | None = None  # exact, calculated (None: the standard's default for the combination)
    start: float | None = None
    low: float | None = None
    high: float | None = None
    derivative: int | None = None  # for der(x): the vr of x
    state: bool = False


@dataclass(frozen=True)
class Structure:
    """The model structure: each output's and each derivative's dependencies (value references of
    states and inputs), in the order of the variables."""

    outputs: tuple[tuple[int, tuple[int, ...]], ...]
    derivatives: tuple[tuple[int, tuple[int, ...]], ...]
    initial_unknowns: tuple[int, ...]


@dataclass(frozen=True)
class Layout:
    n: int
    m: int
    np: int

    @property
    def y(self) -> int:
        return 1

    @property
    def der(self) -> int:
        return self.y + self.n

    @property
    def wrap(self) -> int:
        return self.der + self.n

    @property
    def u(self) -> int:
        return self.wrap + self.n

    @property
    def p(self) -> int:
        return self.u + self.m

    @property
    def cs(self) -> int:
        return self.p + self.np


@dataclass(frozen=True)
class Table:
    variables: tuple[Variable, ...]
    structure: Structure
    layout: Layout
    #: Whether the directional derivatives are exact from the generated Jacobians (no algebraic
    #: configuration reads an action: d project/du is not generated).
    directional: bool
    y_start: tuple[float, ...]
    u_start: tuple[float, ...]


def check(model: Model, system) -> None:
    """ExportError when `model` cannot be an FMU (the reason and the fix)."""
    if not system.configs:
        raise ExportError(f"model `{model.name}` has no configurations: an FMU needs a continuous state; add a CONFIG")
    if len(system.algebraic) == len(system.configs):
        raise ExportError(
            f"model `{model.name}` has no differential configuration (every one is algebraic): an FMU needs a "
            "continuous state; give one a rate d(...)"
        )
    for name in (*system.configs, *system.actions, *system.params):
        if name in RESERVED:
            raise ExportError(
                f"model `{model.name}`: `{name}` is FMI's name of the independent variable; rename it (e.g. `{name}_`)"
            )
    unset = [p for p, v in zip(system.params, model.param_defaults, strict=True) if v is None]
    if unset:
        listed = ", ".join(f"`{p}`" for p in unset)
        raise ExportError(
            f"model `{model.name}`: parameter{'s' if len(unset) > 1 else ''} {listed} "
            f"{'have' if len(unset) > 1 else 'has'} no default, and an FMU's parameters need a start value; "
            f"give {'them' if len(unset) > 1 else 'it'} one (`{unset[0]} = 1.0 in [lo, hi]`)"
        )


def table(model: Model, system, cs: bool) -> Table:
    """The FMU's variables of `model` (its lowered `system`), with the Co-Simulation settings when `cs`."""
    check(model, system)
    docs = {d.name: " ".join(lines(d.doc)) for d in model.declarations}
    n, m, np_ = len(system.configs), len(system.actions), len(system.params)
    lay = Layout(n, m, np_)
    algebraic = set(system.algebraic)
    periodic = [c.periodic for c in model.configs]
    y_bounds = model.config_bounds
    out: list[Variable] = [
        Variable("time", 0, "independent", "continuous", "time (the model's t)", initial=None),
    ]
    y_start = tuple(_start(c.default_value, y_bounds[i]) for i, c in enumerate(model.configs))
    for i, name in enumerate(system.configs):
        doc = docs.get(name, "")
        if i in algebraic:
            note = "algebraic: computed from the states"
            if periodic[i]:
                note += f", wrapped into [{_g(y_bounds[i][0])}, {_g(y_bounds[i][1])})"
            out.append(Variable(name, lay.y + i, "output", "continuous", _join(doc, note), initial="calculated"))
        else:
            note = "continuous state"
            if periodic[i]:
                note += (
                    f", periodic in [{_g(y_bounds[i][0])}, {_g(y_bounds[i][1])}): integrated unwrapped; "
                    f"{name}.wrapped is its wrapped value"
                )
            lo, hi = (None, None) if periodic[i] else _limits(y_bounds[i])
            out.append(
                Variable(
                    name,
                    lay.y + i,
                    "output",
                    "continuous",
                    _join(doc, note),
                    initial="exact",
                    start=y_start[i],
                    low=lo,
                    high=hi,
                    state=True,
                )
            )
    for i, name in enumerate(system.configs):
        if i not in algebraic:
            out.append(
                Variable(
                    f"der({name})",
                    lay.der + i,
                    "local",
                    "continuous",
                    f"d({name})/dt, the model's f",
                    initial="calculated",
                    derivative=lay.y + i,
                )
            )
    for i, name in enumerate(system.configs):
        if i not in algebraic and periodic[i]:
            lo, hi = y_bounds[i]
            out.append(
                Variable(
                    f"{name}.wrapped",
                    lay.wrap + i,
                    "output",
                    "continuous",
                    f"{name} wrapped into [{_g(lo)}, {_g(hi)})",
                    initial="calculated",
                )
            )
    u_start = tuple(_start(None, b) for b in model.action_bounds)
    for k, name in enumerate(system.actions):
        lo, hi = _limits(model.action_bounds[k])
        out.append(
            Variable(name, lay.u + k, "input", "continuous", docs.get(name, ""), start=u_start[k], low=lo, high=hi)
        )
    for j, name in enumerate(system.params):
        decl = model.params[j]
        lo, hi = _limits(decl.range) if decl.range is not None else (None, None)
        out.append(
            Variable(
                name,
                lay.p + j,
                "parameter",
                "tunable",
                docs.get(name, ""),
                initial="exact",
                start=model.param_defaults[j],
                low=lo,
                high=hi,
            )
        )
    if cs:
        for offset, (name, kind, start, bounds, doc) in enumerate(CS_SETTINGS):
            lo, hi = bounds if bounds else (None, None)
            out.append(
                Variable(
                    name,
                    lay.cs + offset,
                    "parameter",
                    "fixed",
                    doc,
                    type=kind,
                    initial="exact",
                    start=start,
                    low=lo,
                    high=hi,
                )
            )
    directional = not _project_reads_actions(system)
    return Table(tuple(out), _structure(system, lay, periodic), lay, directional, y_start, u_start)


def _structure(system, lay: Layout, periodic: list[bool]) -> Structure:
    """Dependencies from the structural nonzeros of df/dy, df/du and d project/dy (and, for an algebraic
    configuration, the actions its expression reads)."""
    n, m = len(system.configs), len(system.actions)
    algebraic = set(system.algebraic)
    jx, ju, jp = system.jac_x.nonzero, system.jac_u.nonzero, system.jac_project.nonzero
    states = [i for i in range(n) if i not in algebraic]
    reads = _project_actions(system)
    outputs = []
    for i in range(n):
        if i in algebraic:
            deps = [lay.y + j for j in states if jp[i * n + j]] + [lay.u + k for k in reads.get(i, ())]
        else:
            deps = [lay.y + i]
        outputs.append((lay.y + i, tuple(deps)))
    outputs += [(lay.wrap + i, (lay.y + i,)) for i in states if periodic[i]]
    derivatives = tuple(
        (
            lay.der + i,
            tuple([lay.y + j for j in states if jx[i * n + j]] + [lay.u + k for k in range(m) if ju[i * m + k]]),
        )
        for i in states
    )
    unknowns = [lay.y + i for i in range(n) if i in algebraic]
    unknowns += [lay.der + i for i in states] + [lay.wrap + i for i in states if periodic[i]]
    return Structure(tuple(outputs), derivatives, tuple(sorted(unknowns)))


def _project_actions(system) -> dict[int, tuple[int, ...]]:
    """The actions each algebraic configuration's expression reads, by configuration index."""
    project = system.project
    actions = {a: k for k, a in enumerate(system.actions)}
    found: dict[int, tuple[int, ...]] = {}
    for index, expr in zip(project.indices, project.exprs, strict=True):
        names = {str(s) for s in getattr(expr, "free_symbols", ())}
        read = tuple(sorted(actions[a] for a in names if a in actions))
        if read:
            found[index] = read
    return found


def _project_reads_actions(system) -> bool:
    return bool(_project_actions(system))


def _limits(bounds: tuple[float, float]) -> tuple[float | None, float | None]:
    lo, hi = bounds
    return (lo if math.isfinite(lo) else None, hi if math.isfinite(hi) else None)


def _start(value: float | None, bounds: tuple[float, float]) -> float:
    """A start value: the model's, else 0 moved into the limits (the nearest limit)."""
    if value is not None:
        return float(value)
    lo, hi = bounds
    return float(min(max(0.0, lo), hi))


def _join(doc: str, note: str) -> str:
    return f"{doc} ({note})" if doc else note[0].upper() + note[1:]


def _g(value: float) -> str:
    return repr(float(value))
