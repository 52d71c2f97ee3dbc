"""The state propagator: a planner's step as `substeps` RK4 steps of the model, each followed by
the algebraic configurations recomputed and the angles wrapped, and every substep judged by the
problem's validity rules.

Native: the model's library (the simulation engine's own, with its batch kernel `dcml_propagate`)
and the planner's checker (`native_checker`: fixed C and the constraints' C, reading the obstacles, bounds and
limits as data) — one ctypes call per planner step, validity included. Without a C compiler: the
generated Python class's `step_rk4` (the same operations as the C kernel, so the same bits), judged
by `PlanningProblem.valid`.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from types import ModuleType
from typing import TYPE_CHECKING

from ..simulation.methods import BY_NAME
from . import footprint

if TYPE_CHECKING:
    from ..language.model import Model
    from .planning_problem import PlanningProblem

ENGINES = ("auto", "native", "python")
#: The runtime's code of the planner's substeps.
_RK4 = BY_NAME["RK4"].native


class StatePropagator:
    """`step(z, u, dt)`, `full(z)` and `allowed(z)` on the differential configurations `z` (a
    sequence) of `problem`; `engine`: "native" or "python" (what "auto" chose). `margin`: how much
    room the planner keeps inside the validity rules."""

    def __init__(self, problem: PlanningProblem, engine: str = "auto", substeps: int = 4, margin: float = 0.0) -> None:
        from ..language import facts
        from ..numeric.compiled import PYTHON_CLASS
        from ..simulation import cache

        model = problem.model
        self.problem, self.margin = problem, margin
        self.numeric = cache.of(model).numeric(model, problem.params)  # the one the check's simulation takes
        self._generated = facts.get(model, PYTHON_CLASS)(list(self.numeric.params))
        self.n, self.m = self.numeric.n, self.numeric.m
        self.differential = tuple(problem.differential)
        self.substeps = substeps
        self.count = 0  # propagations (planner steps) made
        #: every configuration along the last step (the last: its end; the native engine keeps the end only)
        self.motion: list[list[float]] = []
        self.refused = False  # whether a substep of the last step (its end included) is not allowed
        self._end: list[float] = []
        self.engine = "python"
        if engine in ("auto", "native"):
            from ..simulation import native

            why = native.unavailable()
            if why is None:
                self._native(native, model)
            elif engine == "native":
                raise RuntimeError(f"the native engine is unavailable: {why}")

    def _native(self, native: ModuleType, model: Model) -> None:
        from ..simulation import cache
        from ..simulation.actions import Actions
        from . import native_checker

        models = cache.of(model)
        # the simulation engine's library for the model (no action expressions: `simulate` of the
        # plan's piecewise-constant controls takes the same one)
        no_actions = Actions(model.name, models.action_names, (), {}).c_source()
        self._model_lib = native.library(model, models.differential, no_actions)
        self._checker = native_checker.library(self.problem)
        double = ctypes.c_double
        self._p = (double * max(1, len(self.numeric.params)))(*self.numeric.params)
        self._z = (double * max(1, len(self.differential)))()
        self._u = (double * max(1, self.m))()
        self._traj = (double * (self.n * (self.substeps + 1)))()
        self._y = (double * self.n)()
        kernel = self._model_lib.handle.dcml_propagate
        rules, self._arrays = native_checker.rules(self.problem, ctypes.cast(kernel, ctypes.c_void_p).value, self._p)
        self._rules = ctypes.pointer(rules)  # the arrays it points into are held by self._arrays
        self._step = self._checker.handle.dcml_plan_step
        self._valid = self._checker.handle.dcml_plan_valid
        self._kernel = kernel
        self.engine = "native"

    def native_parts(self) -> tuple[ctypes.c_void_p, int, int, int, ctypes.Array]:
        """The native engine's step as addresses, for a caller in C or C++ (the C++ engine): the
        checker's rules (a pointer to `dcml_plan_t`, whose arrays this propagator holds),
        `dcml_plan_step`, `dcml_plan_valid`, the model library's `dcml_propagate`, and the parameters."""
        if self.engine != "native":
            raise RuntimeError("the native engine is not in use")

        def address(f: object) -> int:
            return ctypes.cast(f, ctypes.c_void_p).value or 0

        rules = ctypes.cast(self._rules, ctypes.c_void_p)
        return rules, address(self._step), address(self._valid), address(self._kernel), self._p

    def step(self, z: Sequence[float], u: Sequence[float], dt: float) -> list[float]:
        """The differential configurations after `dt` from `z` under `u`; `refused`: whether one of
        the substeps is not allowed."""
        self.count += 1
        n = self.n
        if self.engine == "native":
            for k in range(len(self.differential)):
                self._z[k] = z[k]
            for j in range(self.m):
                self._u[j] = u[j]
            status = self._step(self._rules, self._z, self._u, dt, self.substeps, self.margin, self._traj)
            self.motion = [
                self._traj[self.substeps * n : (self.substeps + 1) * n]
            ]  # the end only: the C judged the rest
            self.refused = status != 0
        else:
            h = dt / self.substeps
            y = self._generated.project(self._expand(z))
            self.motion = [y]
            self.refused = False

            def step(y: list[float], h: float) -> list[float]:  # the generated RK4 step, which projects
                return self._generated.step_rk4(y, list(u), h)

            for _ in range(self.substeps):  # each substep and the motion to it judged (footprint.substep)
                if self.refused:  # the rest in plain substeps, as the C does (a refused step's end is not used)
                    y = step(y, h)
                else:
                    y, allowed = footprint.substep(self.problem, y, step, h, self.margin)
                    self.refused = not allowed
                self.motion.append(y)
        self._end = [self.motion[-1][i] for i in self.differential]
        return list(self._end)

    def full(self, z: Sequence[float]) -> list[float]:
        """Every configuration (algebraic ones computed, angles wrapped) from the differential ones
        (kept from the last step when `z` is its end: the validity checker asks right after)."""
        if self._end == z:
            return list(self.motion[-1])
        if self.engine == "native":
            x = self._y
            for k, i in enumerate(self.differential):
                x[i] = z[k]
            self._kernel(self._p, 1, x, self._u, 0, 0.0, 0, _RK4, 0, self._traj)  # no step: projected only
            return self._traj[: self.n]
        return self._generated.project(self._expand(z))

    def allowed(self, z: Sequence[float]) -> bool:
        """Whether the state is allowed by the problem's rules (with the margin)."""
        if self._end == z:
            return not self.refused
        y = self.full(z)
        if self.engine == "native":
            for i, v in enumerate(y):
                self._y[i] = v
            return self._valid(self._rules, self._y, self.margin) == 0
        return self.problem.valid(y, self.margin) is None

    def _expand(self, z: Sequence[float]) -> list[float]:
        y = [0.0] * self.n
        for k, i in enumerate(self.differential):
            y[i] = z[k]
        return y
