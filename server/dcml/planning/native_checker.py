"""The planner's native validity checker and step: the fixed C of `validity.c` and the generated C of
the extra constraints and the bodies' poses in one small library (per constraint and pose text and
model: the one without either serves every model), which reads everything else as data at run time —
`Rules`, filled by `rules`: the model library's `dcml_propagate` (called through its address), the
parameters, the algebraic configurations' bounds, the robot's discs and bodies' shapes, the workspace,
the obstacles and their index (`obstacles`), the constraints' limits. So moving, adding or removing
obstacles, or changing any bound or limit, builds nothing; the model's own library is the simulation
engine's, shared with `simulate` and `propagate`.

Constraints are compiled rather than interpreted: an expression interpreter in C would be slower and
would need its own copy of every function of the language, where `exprs.to_c` already spells them.
Their parameters are read from the parameter array, so other parameter values build nothing either.

`dcml_plan_valid(rules, y, margin)` (0: allowed) and `dcml_plan_step(rules, z, u, dt, substeps,
margin, traj)` (0: every substep allowed and the motion between them clear by `footprint`'s
clearance rule; else the first refused substep, 1-based) judge by the rules of
`PlanningProblem.valid` (which the independent check uses, and a test compares with these);
`dcml_plan_judge_rows` judges one step of many runs at once (a Monte Carlo's).
"""

from __future__ import annotations

import ctypes
import functools
import itertools
from collections.abc import Callable
from importlib import resources
from typing import TYPE_CHECKING

import numpy as np

from ..simulation import exprs, methods
from . import footprint, obstacles
from .planning_problem import PlanningProblem

if TYPE_CHECKING:
    from ..simulation.exprs import Slot
    from ..simulation.native import Library

#: `dcml_propagate`'s code for RK4 (its `method`), from the one table of methods.
RK4 = methods.BY_NAME["RK4"].native


@functools.cache
def fixed_source() -> str:
    """The checker's fixed C (package data)."""
    return resources.files(__package__).joinpath("validity.c").read_text(encoding="utf-8")


def constraints_source(problem: PlanningProblem) -> str:
    """`dcml_plan_constraints(y, p, low, high, margin)`: 3 when a constraint's value is outside its
    limits (given at run time), else 0 — from numbers, indices and checked names only."""
    names = problem.config_names
    params = [p.name for p in problem.model.params]
    lines = []
    for k, (constraint, _) in enumerate(problem.constraints):
        text = exprs.to_c(exprs.parse(constraint.text), c_resolver(names, params))
        lines.append(
            f"    {{ double v = {text};\n      if (!(v >= low[{k}] + margin && v <= high[{k}] - margin)) return 3; }}"
        )
    poses = []
    for k, body in enumerate(problem.bodies):
        for j, text in enumerate(body.texts):
            poses.append(f"    pose[{3 * k + j}] = {exprs.to_c(exprs.parse(text), c_resolver(names, params))};")
    return (
        "#include <math.h>\n"
        + exprs.C_HELPERS
        + "int dcml_plan_constraints(const double *y, const double *p, const double *low, const double *high,"
        + " double margin)\n{\n    (void)y; (void)p; (void)low; (void)high; (void)margin;\n"
        + "".join(line + "\n" for line in lines)
        + "    return 0;\n}\n"
        + "void dcml_plan_poses(const double *y, const double *p, double *pose)\n{\n"
        + "    (void)y; (void)p; (void)pose;\n"
        + "".join(line + "\n" for line in poses)
        + "}\n"
    )


def c_resolver(names: tuple[str, ...], params: list[str]) -> Callable[[str], Slot]:
    """Where a constraint's names are in C: a configuration in `y`, a parameter in `p` (so that its
    value is data), a constant's value."""
    from ..language.builtins import CONSTANTS

    def resolve(name: str) -> Slot:
        if name in names:
            return ("y", names.index(name))
        if name in params:
            return ("p", params.index(name))
        return ("value", CONSTANTS[name].value)

    return resolve


def library(problem: PlanningProblem) -> Library:
    """The checker's library for the problem's constraints (BuildError if it cannot be built)."""
    from ..simulation import native_build

    sources = {"dcml_plan_valid.c": fixed_source(), "dcml_plan_constraints.c": constraints_source(problem)}
    lib = native_build.standalone(sources)
    handle, P = lib.handle, ctypes.POINTER
    handle.dcml_plan_step.restype = ctypes.c_int
    handle.dcml_plan_step.argtypes = [
        P(Rules), P(ctypes.c_double), P(ctypes.c_double), ctypes.c_double, ctypes.c_long, ctypes.c_double,
        P(ctypes.c_double),
    ]  # fmt: skip
    handle.dcml_plan_valid.restype = ctypes.c_int
    handle.dcml_plan_valid.argtypes = [P(Rules), P(ctypes.c_double), ctypes.c_double]
    handle.dcml_plan_judge_rows.restype = None
    handle.dcml_plan_judge_rows.argtypes = [
        P(Rules), ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p,
    ]  # fmt: skip
    handle.dcml_plan_size.restype = ctypes.c_long
    if handle.dcml_plan_size() != ctypes.sizeof(Rules):  # a field added to one and not the other
        raise AssertionError(
            f"dcml_plan_t has {handle.dcml_plan_size()} bytes, native_checker.Rules {ctypes.sizeof(Rules)}"
        )
    return lib


_I32, _I64, _D, _V = ctypes.c_int32, ctypes.c_int64, ctypes.c_double, ctypes.c_void_p


class Rules(ctypes.Structure):
    """`dcml_plan_t` (see validity.c)."""

    _fields_ = [
        ("propagate", _V), ("p", _V), ("nx", _I32), ("nd", _I32), ("method", _I32), ("diff", _V),
        ("nbounds", _I32), ("bound_index", _V), ("bound_low", _V), ("bound_high", _V),
        ("footprint", _I32), ("npoints", _I32), ("points", _V), ("radius", _D),
        ("nbodies", _I32), ("body_kind", _V), ("body_offset", _V), ("body_size", _V), ("body_data", _V),
        ("body_reach", _V), ("has_workspace", _I32), ("sweep", _I32), ("workspace", _D * 4),
        ("nobstacles", _I64), ("kind", _V), ("offset", _V), ("size", _V), ("data", _V), ("reach", _V),
        ("first", _V), ("gx0", _D), ("gy0", _D), ("cell", _D), ("nlevels", _I32), ("levels", _V),
        ("level_range", _V), ("level_cells", _V), ("cell_key", _V), ("cell_start", _V), ("cell_items", _V),
        ("mask", _I64), ("bucket_start", _V), ("bucket_cells", _V), ("examined", _V),
        ("nconstraints", _I32), ("c_low", _V), ("c_high", _V),
    ]  # fmt: skip


#: The robot's footprint codes (`PLAN_DISCS` in validity.c): a disc of the robot's radius at each point;
#: `PLAN_BODIES`: bodies too.
DISCS, BODIES = 0, 1


def rules(problem: PlanningProblem, propagate: int, params: ctypes.Array) -> tuple[Rules, tuple]:
    """The checker's data for `problem`, with the model library's `dcml_propagate` at address
    `propagate` and the parameter values `params`; (rules, the arrays it points into: keep them
    as long as `rules` is used)."""

    def array(values, dtype) -> np.ndarray:
        return np.ascontiguousarray(np.array(values, dtype=dtype).reshape(-1) if len(values) else np.zeros(1, dtype))

    grid = problem.obstacle_index
    diff = array(problem.differential, np.int32)
    bound_index = array([i for i, _, _ in problem.checked_bounds], np.int32)
    bound_low = array([low for _, low, _ in problem.checked_bounds], np.float64)
    bound_high = array([high for _, _, high in problem.checked_bounds], np.float64)
    points = array([i for pair in problem.points for i in pair], np.int32)
    bodies = problem.bodies
    body_kind = array([obstacles.KINDS[b.kind] for b in bodies], np.int32)
    body_numbers = [[v for item in b.data for v in (item if isinstance(item, tuple) else (item,))] for b in bodies]
    body_size = array([len(n) for n in body_numbers], np.int32)
    body_offset = array(list(itertools.accumulate([0, *map(len, body_numbers)]))[:-1], np.int64)
    body_data = array([v for n in body_numbers for v in n], np.float64)
    body_reach = array([(*b.circle, b.reach) for b in bodies], np.float64)
    workspace = problem.workspace
    low = array([c.low for c, _ in problem.constraints], np.float64)
    high = array([c.high for c, _ in problem.constraints], np.float64)
    arrays = (diff, bound_index, bound_low, bound_high, points, body_kind, body_size, body_offset, body_data)
    arrays += (body_reach, low, high, grid, params)

    def at(a: np.ndarray) -> int:
        return a.ctypes.data

    made = Rules(
        propagate, ctypes.addressof(params), len(problem.config_names), len(problem.differential), RK4, at(diff),
        len(problem.checked_bounds), at(bound_index), at(bound_low), at(bound_high),
        BODIES if bodies else DISCS, len(problem.points), at(points), problem.table.robot_radius,
        len(bodies), at(body_kind), at(body_offset), at(body_size), at(body_data), at(body_reach),
        int(workspace is not None), int(footprint.judged(problem)), (ctypes.c_double * 4)(*(workspace or (0, 0, 0, 0))),
        grid.count, at(grid.kind), at(grid.offset), at(grid.size), at(grid.data), at(grid.reach), at(grid.first),
        grid.origin[0], grid.origin[1], grid.cell, len(grid.levels), at(grid.levels), at(grid.level_range),
        at(grid.level_cells), at(grid.cell_key), at(grid.cell_start), at(grid.cell_items), grid.mask,
        at(grid.bucket_start), at(grid.bucket_cells), None, len(problem.constraints), at(low), at(high),
    )  # fmt: skip
    return made, arrays
