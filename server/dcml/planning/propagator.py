"""The state propagator: a planner's step as `substeps` RK4 steps of the model, each followed by
the algebraic configurations recomputed and the angles wrapped — the simulation layer's batch
kernel `dcml_propagate` (compiled C, one ctypes call per planner step) or, without a C compiler,
the same arithmetic in Python on the generated Python code. The states between the substeps are
kept, so the validity checker judges the motion, not only where it ends."""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from typing import Any

ENGINES = ("auto", "native", "python")


class Stepper:
    """`step(z, u, dt)` and `full(z)` on the differential configurations `z` (a sequence), for one
    model with fixed parameters; `engine`: "native" or "python" (what "auto" chose)."""

    def __init__(self, model: Any, params: dict[str, float], engine: str = "auto", substeps: int = 4) -> None:
        from .. import numeric
        from ..language import facts
        from ..numeric.compiled import PYTHON_CLASS

        self.numeric = numeric.compile(model, params=params)
        self._generated = facts.get(model, PYTHON_CLASS)(list(self.numeric.params))
        self.n, self.m = self.numeric.n, self.numeric.m
        algebraic = set(self.numeric.algebraic)
        self.differential = tuple(i for i in range(self.n) if i not in algebraic)
        self.substeps = substeps
        self.count = 0  # propagations (planner steps) made
        #: every configuration at the start of the last step, after each substep (the last: its end)
        self.motion: list[list[float]] = []
        self._end: list[float] = []
        self.engine = "python"
        if engine in ("auto", "native"):
            from ..simulation import native

            why = native.unavailable()
            if why is None:
                self._native(native, model)
            elif engine == "native":
                raise RuntimeError(f"the native engine is unavailable: {why}")

    def _native(self, native: Any, model: Any) -> None:
        from ..simulation.actions import Actions

        no_actions = Actions(model.name, tuple(a.name for a in model.actions), (), {}).c_source()
        lib = native.library(model, self.differential, no_actions)
        double = ctypes.c_double
        self._p = (double * max(1, len(self.numeric.params)))(*self.numeric.params)
        self._x = (double * self.n)()
        self._u = (double * max(1, self.m))()
        self._out = (double * (self.n * (self.substeps + 1)))()
        self._kernel = lib.handle.dcml_propagate
        self.engine = "native"

    def step(self, z: Sequence[float], u: Sequence[float], dt: float) -> list[float]:
        """The differential configurations after `dt` from `z` under `u`; `motion` holds every
        configuration along the way."""
        self.count += 1
        h, n = dt / self.substeps, self.n
        if self.engine == "native":
            x, out = self._x, self._out
            for k, i in enumerate(self.differential):
                x[i] = z[k]
            for j in range(self.m):
                self._u[j] = u[j]
            self._kernel(self._p, 1, x, self._u, 0, h, self.substeps, 0, 1, out)
            flat = out[:]
            self.motion = [flat[s * n : (s + 1) * n] for s in range(self.substeps + 1)]
        else:
            y = self._generated.project(self._expand(z))
            self.motion = [y]
            for _ in range(self.substeps):
                y = self._rk4(y, u, h)
                self.motion.append(y)
        self._end = [self.motion[-1][i] for i in self.differential]
        return list(self._end)

    def full(self, z: Sequence[float]) -> list[float]:
        """Every configuration (algebraic ones computed, angles wrapped) from the differential ones
        (kept from the last step when `z` is its end: the validity checker asks right after)."""
        if self._end == z:
            return list(self.motion[-1])
        if self.engine == "native":
            x, out = self._x, self._out
            for k, i in enumerate(self.differential):
                x[i] = z[k]
            self._kernel(self._p, 1, x, self._u, 0, 0.0, 0, 0, 0, out)
            return out[: self.n]
        return self._generated.project(self._expand(z))

    def _expand(self, z: Sequence[float]) -> list[float]:
        y = [0.0] * self.n
        for k, i in enumerate(self.differential):
            y[i] = z[k]
        return y

    def _rk4(self, y: list[float], u: Sequence[float], h: float) -> list[float]:
        """The C kernel's step in Python, on the generated Python's scalar functions (same order of
        operations, so the same numbers up to the last bits)."""
        model = self._generated
        model.set_action(list(u))
        k1 = model.rhs(0.0, y)
        k2 = model.rhs(0.0, [a + 0.5 * h * b for a, b in zip(y, k1, strict=True)])
        k3 = model.rhs(0.0, [a + 0.5 * h * b for a, b in zip(y, k2, strict=True)])
        k4 = model.rhs(0.0, [a + h * b for a, b in zip(y, k3, strict=True)])
        y = [a + (h / 6.0) * (b + 2.0 * (c + d) + e) for a, b, c, d, e in zip(y, k1, k2, k3, k4, strict=True)]
        return model.project(y)
