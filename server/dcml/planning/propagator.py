"""The state propagator: one RK4 step of the model, then the algebraic configurations recomputed and
the angles wrapped — the simulation layer's batch kernel `dcml_propagate` (compiled C, one ctypes
call per step) or, without a C compiler, the same step with NumPy (`propagate_numpy`)."""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from typing import Any

ENGINES = ("native", "python")


class Stepper:
    """`step(z, u, dt)` and `full(z)` on the differential configurations `z` (a sequence), for one
    model with fixed parameters; `engine` says which ("native" or "python")."""

    def __init__(self, model: Any, params: dict[str, float], engine: str = "auto") -> None:
        from .. import numeric
        from ..language import facts
        from ..numeric.compiled import PYTHON_CLASS

        self.numeric = numeric.compile(model, params=params)
        self._generated = facts.get(model, PYTHON_CLASS)(list(self.numeric.params))
        self.n, self.m = self.numeric.n, self.numeric.m
        algebraic = set(self.numeric.algebraic)
        self.differential = tuple(i for i in range(self.n) if i not in algebraic)
        self.count = 0  # propagations made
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
        self._out = (double * self.n)()
        self._kernel = lib.handle.dcml_propagate
        self.engine = "native"

    def step(self, z: Sequence[float], u: Sequence[float], dt: float) -> list[float]:
        """The differential configurations after one RK4 step of `dt` from `z` under `u`."""
        self.count += 1
        if self.engine == "native":
            x, out = self._x, self._out
            for k, i in enumerate(self.differential):
                x[i] = z[k]
            for j in range(self.m):
                self._u[j] = u[j]
            self._kernel(self._p, 1, x, self._u, 0, dt, 1, 0, 0, out)
            return [out[i] for i in self.differential]
        y = self._rk4(self._expand(z), u, dt)
        return [y[i] for i in self.differential]

    def full(self, z: Sequence[float]) -> list[float]:
        """Every configuration (algebraic ones computed, angles wrapped) from the differential ones."""
        if self.engine == "native":
            x, out = self._x, self._out
            for k, i in enumerate(self.differential):
                x[i] = z[k]
            self._kernel(self._p, 1, x, self._u, 0, 0.0, 0, 0, 0, out)
            return out[:]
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
        y = model.project(y)
        k1 = model.rhs(0.0, y)
        k2 = model.rhs(0.0, [a + 0.5 * h * b for a, b in zip(y, k1, strict=True)])
        k3 = model.rhs(0.0, [a + 0.5 * h * b for a, b in zip(y, k2, strict=True)])
        k4 = model.rhs(0.0, [a + h * b for a, b in zip(y, k3, strict=True)])
        y = [a + (h / 6.0) * (b + 2.0 * (c + d) + e) for a, b, c, d, e in zip(y, k1, k2, k3, k4, strict=True)]
        return model.project(y)
