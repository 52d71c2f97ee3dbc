"""A feedback law that reads an algebraic configuration whose equation reads an action: the actions
are passed to the algebraic configurations' computation, in every engine and in `propagate`."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dcml.simulation import SimulationError, native, propagate, simulate

from .models import model

HAS_CC = native.unavailable() is None
ENGINES = ["scipy", pytest.param("native", marks=pytest.mark.skipif(not HAS_CC, reason="no working C compiler"))]

# v reads the action a; w reads v (an algebraic configuration reading another one).
FEEDBACK = """
BEGIN Feedback
ACTION : a, b;
CONFIG : x, v, w;
d(x) = b;
v = x + 2 * a;
w = 3 * v;
END;
"""


def _closed_form(t):
    """a = t, b = -v = -(x + 2t), x(0) = 0: x = 2 - 2t - 2 exp(-t)."""
    return 2 - 2 * t - 2 * np.exp(-t)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("law", ["-v", "-w / 3"])
def test_a_law_reading_an_algebraic_configuration_sees_the_actions(engine, law):
    tr = simulate(model(FEEDBACK), {"x": 0.0}, {"a": "t", "b": law}, 3.0, outputs=0.25, engine=engine, rtol=1e-11)
    np.testing.assert_allclose(tr["x"], _closed_form(tr.t), rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr["v"], tr["x"] + 2 * tr.t, rtol=0, atol=1e-14)
    np.testing.assert_allclose(tr["w"], 3 * tr["v"], rtol=0, atol=1e-13)
    np.testing.assert_allclose(tr["b"], -tr["v"], rtol=0, atol=1e-13)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_constant_action_reaches_the_law_too(engine):
    """a = 1 held, b = -v: x = 2 exp(-t) - 2 (the first evaluation of f included)."""
    tr = simulate(model(FEEDBACK), {"x": 0.0}, {"a": 1.0, "b": "-v"}, 2.0, outputs=0.5, engine=engine, rtol=1e-11)
    np.testing.assert_allclose(tr["x"], 2 * np.exp(-tr.t) - 2, rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr["b"], -(tr["x"] + 2), rtol=0, atol=1e-13)


def test_the_fixed_step_path_sees_the_actions():
    """RK4 without the native engine (NumPy) and with it give the same closed form."""
    engines = ["scipy", *(["native"] if HAS_CC else [])]
    for engine in engines:
        tr = simulate(
            model(FEEDBACK), {"x": 0.0}, {"a": "t", "b": "-v"}, 2.0, outputs=1e-3, method="RK4", engine=engine
        )
        np.testing.assert_allclose(tr["x"], _closed_form(tr.t), rtol=0, atol=1e-10)


def test_an_initial_algebraic_value_is_checked_with_the_actions():
    """v(0) = x(0) + 2 a(0) = 2 with a = 1: giving v = 2 is consistent, v = 0 is not."""
    m = model(FEEDBACK)
    tr = simulate(m, {"x": 0.0, "v": 2.0}, {"a": 1.0, "b": "-v"}, 1.0, outputs=1.0)
    assert tr["v"][0] == 2.0
    with pytest.raises(SimulationError, match=r"x0: 0 disagrees with 2, the value Feedback's equation for `v`"):
        simulate(m, {"x": 0.0, "v": 0.0}, {"a": 1.0, "b": "-v"}, 1.0)


def test_a_law_that_needs_itself_is_an_algebraic_loop():
    """a = v, but v reads a: no order computes them."""
    with pytest.raises(SimulationError, match="`a` = `v` reads `v`, whose equation reads the action `a`"):
        simulate(model(FEEDBACK), {"x": 0.0}, {"a": "v", "b": 0.0}, 1.0)


def test_a_law_chain_through_two_actions():
    """a = 1 + t reads no state, b = -w / 3 reads w, which reads a: a first, then b."""
    for engine in ["scipy", *(["native"] if HAS_CC else [])]:
        tr = simulate(model(FEEDBACK), {"x": 0.0}, {"a": "1 + t", "b": "-w / 3"}, 1.0, outputs=0.5, engine=engine)
        np.testing.assert_allclose(tr["b"], -(tr["x"] + 2 * (1 + tr.t)), rtol=0, atol=1e-13)


@pytest.mark.parametrize("engine", ["numpy", pytest.param("native", marks=pytest.mark.skipif(not HAS_CC, reason="cc"))])
def test_propagate_projects_with_the_actions(engine):
    """Every state propagate gives has v = x + 2a for the action of the step that led to it."""
    m = model(FEEDBACK)
    X0 = np.zeros((3, 3))
    U = np.array([[1.0, 0.5], [2.0, -1.0], [0.0, 3.0]])
    X = propagate(m, X0, U, 0.1, 5, engine=engine, trajectory=True)
    np.testing.assert_allclose(X[..., 1], X[..., 0] + 2 * U[:, None, 0], atol=1e-14)
    np.testing.assert_allclose(X[..., 2], 3 * X[..., 1], atol=1e-13)
    per_step = np.repeat(U[:, None, :], 5, axis=1) * np.linspace(1, 2, 5)[None, :, None]
    X = propagate(m, X0, per_step, 0.1, 5, engine=engine, trajectory=True)
    np.testing.assert_allclose(X[:, 1:, 1], X[:, 1:, 0] + 2 * per_step[..., 0], atol=1e-14)
    np.testing.assert_allclose(X[:, 0, 1], 2 * per_step[:, 0, 0], atol=1e-14)  # the start: the first step's action
    assert math.isfinite(propagate(m, X0, np.zeros((3, 0, 2)), 0.1, 0, engine=engine).sum())


def test_a_scenario_checks_an_initial_algebraic_value_with_the_actions(tmp_path):
    """The scenario's [initial] v = 2 agrees with v = x + 2 a at a = 1 (not with a = 0)."""
    from dcml import scenario as S

    (tmp_path / "fb.dcml").write_text(FEEDBACK, encoding="utf-8")
    toml = '[model]\nfile = "fb.dcml"\n[initial]\nx = 0\nv = {v}\n[actions]\na = 1\nb = "-v"\n[simulation]\nt_end = 1\n'
    (tmp_path / "good.toml").write_text(toml.format(v=2), encoding="utf-8")
    scenario = S.read(tmp_path / "good.toml")
    setup = S.bind_simulation(scenario, model(FEEDBACK))
    assert setup.algebraic == {"v": 2.0, "w": 6.0}
    (tmp_path / "bad.toml").write_text(toml.format(v=0), encoding="utf-8")
    with pytest.raises(S.ScenarioError, match=r"initial\.v: 0 disagrees with 2"):
        S.bind_simulation(S.read(tmp_path / "bad.toml"), model(FEEDBACK))
