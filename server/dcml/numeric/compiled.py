"""`compile(model, params)`: the generated Python class of a model, loaded in memory, behind an
array API."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .. import generated_store
from ..language import facts, values
from ..language.model import Model


def _generated_class(model: Model) -> type:
    """Generate the model's Python class and load it without files. One of the model's stages
    (see `dcml.language.facts`): kept once per model text, and built on the "lowered" stage that
    code generation shares; its source is kept on disk too (`generated_store`), so another process
    loads it without generating it (nor importing SymPy)."""
    return generated_store.generated_class(model, "python", "dcml.numeric.generated")


PYTHON_CLASS = facts.register("python-class", _generated_class)


def _parameter_values(model: Model, params: Mapping[str, float] | Sequence[float] | None) -> tuple[float, ...]:
    """Values in PARAM order, bound by the core's rule (`dcml.language.values`: by name with the
    defaults filling the others, or a sequence in PARAM order; within the limits), its errors as
    ValueError in Python's words."""
    try:
        return tuple(values.parameters(model, params).values())
    except values.ValuesError as error:
        refused = ValueError(python_message(model, error))
        refused.binding = error  # type: ignore[attr-defined]  # which rule, for callers that word it again
        raise refused from None


def python_message(model: Model, error: values.ValuesError) -> str:
    """A binding error in the words of a Python call's `params=` argument."""
    quoted = ", ".join(map(repr, error.names))
    if error.reason == "missing":
        return (
            f"model `{model.name}` needs a value for {quoted} "
            f"({'it has' if len(error.names) == 1 else 'they have'} no default)"
        )
    if error.reason == "unknown" and error.actually is None:
        return f"model `{model.name}` has no parameter {quoted}; {error.fix}"
    if error.reason in ("number", "count"):
        return error.problem
    return f"params: {error}"


@dataclass(frozen=True)
class NumericModel:
    model: Model
    params: tuple[float, ...]
    _cls: type

    @property
    def configurations(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.model.configs)

    @property
    def actions(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.model.actions)

    @property
    def parameters(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.model.params)

    @property
    def algebraic(self) -> tuple[int, ...]:
        """Indices of the algebraic configurations."""
        return tuple(self._cls.algebraic)

    @property
    def defaults(self) -> dict[str, float]:
        """The parameters' defaults, by name (only those that have one)."""
        return dict(self._cls.PARAM_DEFAULTS)

    @property
    def action_bounds(self) -> np.ndarray:
        """(m, 2): each action's [lo, hi], ±inf where unbounded."""
        return np.array(self._cls.ACTION_BOUNDS, dtype=float).reshape(self.m, 2)

    @property
    def config_bounds(self) -> np.ndarray:
        """(n, 2): each configuration's [lo, hi], ±inf where unbounded; a periodic one's range."""
        return np.array(self._cls.CONFIG_BOUNDS, dtype=float).reshape(self.n, 2)

    @property
    def periodic(self) -> np.ndarray:
        """(n,) bools: the configurations `project` wraps into their range, [lo, hi)."""
        return np.array(self._cls.PERIODIC, dtype=bool).reshape(self.n)

    @property
    def n(self) -> int:
        return len(self.model.configs)

    @property
    def m(self) -> int:
        return len(self.model.actions)

    def with_params(self, params: Mapping[str, float] | Sequence[float]) -> NumericModel:
        return NumericModel(self.model, _parameter_values(self.model, params), self._cls)

    def _instance(self, u=None):
        inst = self._cls(self.params)
        if u is not None:
            inst.set_action(u)
        return inst

    def _call(self, scalar: str, batch: str, x, u):
        x = np.asarray(x, dtype=float)
        u = np.asarray(u, dtype=float)
        if x.shape[-1:] != (self.n,) or u.shape[-1:] != (self.m,):
            raise ValueError(f"states must have shape (..., {self.n}) and actions (..., {self.m})")
        if x.ndim == 1 and u.ndim == 1:
            return np.asarray(getattr(self._instance(u.tolist()), scalar)(0.0, x.tolist()), dtype=float)
        return getattr(self._instance(), batch)(x, u)

    def f(self, x, u) -> np.ndarray:
        """dx/dt = f(x, u; p): shape (..., n)."""
        return self._call("rhs", "rhs_batch", x, u)

    def jac_x(self, x, u) -> np.ndarray:
        """∂f/∂x: shape (..., n, n), J[..., i, j] = ∂f_i/∂x_j."""
        return self._call("jac", "jac_batch", x, u)

    def jac_u(self, x, u) -> np.ndarray:
        """∂f/∂u: shape (..., n, m)."""
        return self._call("jac_u", "jac_u_batch", x, u)

    def project(self, x, u=None) -> np.ndarray:
        """x with the algebraic configurations recomputed from the differential ones and the
        periodic ones wrapped into their range, [lo, hi) (every target's formula). `u` matters
        only when an algebraic configuration's equation reads an action (default: zeros)."""
        x = np.asarray(x, dtype=float)
        u = np.zeros(self.m) if u is None else np.asarray(u, dtype=float)
        if x.shape[-1:] != (self.n,) or u.shape[-1:] != (self.m,):
            raise ValueError(f"states must have shape (..., {self.n}) and actions (..., {self.m})")
        return self._instance().project_batch(x, u)

    def jac_project(self, x, u=None) -> np.ndarray:
        """∂project/∂x: shape (..., n, n), identity rows where the projection leaves x alone (a wrap
        counts 1); an algebraic configuration's row is its equation's derivative. `u` as in `project`."""
        x = np.asarray(x, dtype=float)
        u = np.zeros(self.m) if u is None else np.asarray(u, dtype=float)
        if x.shape[-1:] != (self.n,) or u.shape[-1:] != (self.m,):
            raise ValueError(f"states must have shape (..., {self.n}) and actions (..., {self.m})")
        return self._instance().jac_project_batch(x, u)

    def step_kernel(self, step: str) -> Callable:
        """The generated batched step `step` (`step_rk4`, `step_euler`: `dcml.codegen.kernels.STEPS`)
        with these parameters: (Y (..., n), U (..., m), h) -> Y⁺ (..., n), projected."""
        return getattr(self._instance(), f"{step}_batch")

    def ode(self, u) -> tuple[Callable, Callable]:
        """(fun, jac) with the action held at `u`, for scipy.integrate.solve_ivp."""
        inst = self._instance(np.asarray(u, dtype=float).tolist())
        return inst.rhs, inst.jac


def compile(model: Model, params: Mapping[str, float] | Sequence[float] | None = None) -> NumericModel:
    """A checked model with parameter values, ready to evaluate (see the package docstring):
    `params` by name (the defaults fill the others; None: the defaults alone) or in PARAM order;
    ValueError names a parameter with neither a value nor a default."""
    if model.has_errors:
        raise ValueError(f"model `{model.name}` has errors")
    return NumericModel(model, _parameter_values(model, params), facts.get(model, PYTHON_CLASS))
