"""The FMUs' directional derivatives (fmi3GetDirectionalDerivative, fmi2GetDirectionalDerivative) are the
generated Jacobians: each state derivative's row df_i/dx, df_i/du and each algebraic output's d project/dx,
taken column by column with unit seeds at seeded random states and inputs, match the Python backend's
generated Jacobians (`dcml.numeric`) to 1e-12 (relative to the entry, at least 1), and a central difference
of the FMU's own derivatives to 1e-6 (they are the derivatives of what the FMU integrates)."""

from __future__ import annotations

import dcml.numeric
import numpy as np
import pytest

from .conftest import exportable
from .fmu_runs import _Instance

#: One worker builds the FMUs once for every test here (`conftest.builds`) rather than each worker again.
pytestmark = pytest.mark.xdist_group("fmu")


def _draw(rng, bounds, size):
    lo, hi = np.asarray(bounds, dtype=float).T
    lo, hi = np.where(np.isfinite(lo), lo, -2.0), np.where(np.isfinite(hi), hi, 2.0)
    return rng.uniform(lo, hi) if size else np.zeros(0)


@pytest.mark.slow
@pytest.mark.parametrize("fmi", [3, 2])
@pytest.mark.parametrize("key", exportable(), ids="-".join)
def test_directional_derivatives_are_the_generated_jacobians(builds, key, fmi):
    built = builds.get(key, fmi)
    model = built.model
    numeric = dcml.numeric.compile(model)
    algebraic = set(numeric.algebraic)
    configs = list(numeric.configurations)
    states = [i for i in range(numeric.n) if i not in algebraic]
    inst = _Instance(built.folder, fmi, "me")
    inst.initialize()
    rng = np.random.default_rng(26)
    derivative = inst.fmu.getDirectionalDerivative
    worst = 0.0
    for _ in range(3):
        x = rng.uniform(-2.0, 2.0, numeric.n)
        u = _draw(rng, numeric.action_bounds, numeric.m)
        inst.set({configs[i]: x[i] for i in states})
        inst.set(dict(zip(numeric.actions, u, strict=True)))
        full = numeric.project(x, u)
        full[states] = x[states]  # f reads the states as integrated, the algebraic ones computed
        jx, ju = numeric.jac_x(full, u), numeric.jac_u(full, u)
        jp = np.array(numeric._instance(list(u)).jac_project(list(x)))  # the generated d project/dy
        knowns = [inst.vr[configs[j]] for j in states] + [inst.vr[a] for a in numeric.actions]
        rows = [(f"der({configs[i]})", np.concatenate([jx[i, states], ju[i]])) for i in states]
        rows += [(configs[a], np.concatenate([jp[a, states], np.zeros(numeric.m)])) for a in sorted(algebraic)]
        unknowns = [inst.vr[name] for name, _ in rows]
        want = np.array([row for _, row in rows])
        got = np.zeros_like(want)
        for j in range(len(knowns)):
            seed = [1.0 if k == j else 0.0 for k in range(len(knowns))]
            got[:, j] = derivative(unknowns, knowns, seed)
        worst = max(worst, float(np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want)))))
        # a central difference of the FMU's own derivatives, state by state
        h = 1e-6
        der = [f"der({configs[i]})" for i in states]
        for col, j in enumerate(states):
            inst.set({configs[j]: x[j] + h})
            up = np.array(inst.get(der))
            inst.set({configs[j]: x[j] - h})
            down = np.array(inst.get(der))
            inst.set({configs[j]: x[j]})
            assert np.allclose((up - down) / (2 * h), got[: len(states), col], rtol=1e-6, atol=1e-6)
    inst.free()
    assert worst <= 1e-12
