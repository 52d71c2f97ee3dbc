"""propagate(): N states at once, RK4 and Euler, NumPy and native paths, projection after each step."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dcml.simulation import SimulationError, native, propagate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .models import BART, DIFF_DRIVE, model

HAS_CC = native.unavailable() is None
ENGINES = ["numpy", pytest.param("native", marks=pytest.mark.skipif(not HAS_CC, reason="no working C compiler"))]


def _bart_states(n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    X = np.zeros((n, 9))
    X[:, 3:9] = rng.normal(size=(n, 6))
    X[:, 3] += 1.0  # the units apart
    return X, rng.uniform(-10, 10, size=(n, 4))


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_algebraic_configurations_are_projected_and_angles_wrapped_after_every_step(engine, method):
    X0, U = _bart_states(50)
    X = propagate(model(BART), X0, U, 0.05, 40, method=method, engine=engine, trajectory=True)
    assert X.shape == (50, 41, 9)
    np.testing.assert_allclose(X[..., 0], (X[..., 3] + X[..., 6]) / 2, atol=1e-14)
    np.testing.assert_allclose(X[..., 1], (X[..., 4] + X[..., 7]) / 2, atol=1e-14)
    theta = np.arctan2(X[..., 4] - X[..., 7], X[..., 3] - X[..., 6]) + math.pi / 4
    np.testing.assert_allclose(np.remainder(X[..., 2] - theta + math.pi, 2 * math.pi) - math.pi, 0, atol=1e-12)
    for i in (2, 5, 8):  # periodic: wrapped into [-pi, pi)
        assert X[..., i].min() >= -math.pi and X[..., i].max() < math.pi
    assert np.abs(X[:, 1:, 5]).max() > 2.0  # the wheels' speeds turn the units far enough to wrap
    last = propagate(model(BART), X0, U, 0.05, 40, method=method, engine=engine)
    np.testing.assert_array_equal(last, X[:, -1])


@pytest.mark.skipif(not HAS_CC, reason="no working C compiler")
@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_native_and_numpy_paths_agree(method):
    X0, U = _bart_states(200)
    a = propagate(model(BART), X0, U, 0.01, 100, method=method, engine="numpy")
    b = propagate(model(BART), X0, U, 0.01, 100, method=method, engine="native")
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    per_step = np.repeat(U[:, None, :], 100, axis=1) * np.linspace(0.5, 1.5, 100)[None, :, None]
    a = propagate(model(BART), X0, per_step, 0.01, 100, method=method, engine="numpy", trajectory=True)
    b = propagate(model(BART), X0, per_step, 0.01, 100, method=method, engine="native", trajectory=True)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


@pytest.mark.parametrize("engine", ENGINES)
def test_rk4_is_fourth_order_on_the_circle_and_euler_first(engine):
    m = model(DIFF_DRIVE)
    r, L, ul, ur = 0.033, 0.16, 2.0, 30.0
    v, w = r / 2 * (ul + ur), r / L * (ur - ul)
    T = 1.0
    exact = np.array([v / w * math.sin(w * T), v / w * (1 - math.cos(w * T))])

    def error(method, steps):
        X = propagate(m, np.zeros((2, 3)), [ul, ur], T / steps, steps, method=method, engine=engine)
        return np.abs(X[0, :2] - exact).max()

    assert 12 < error("rk4", 20) / error("rk4", 40) < 20
    assert 1.6 < error("euler", 200) / error("euler", 400) < 2.4


def test_bad_shapes_and_values_are_refused():
    m = model(DIFF_DRIVE)
    for args, kwargs, message in [
        ((np.zeros((4, 2)), np.zeros((4, 2)), 0.1, 3), {}, "X0 must have shape \\(N, 3\\)"),
        ((np.zeros((4, 3)), np.zeros((4, 5, 2)), 0.1, 3), {}, "U must have shape"),
        ((np.zeros((4, 3)), np.zeros((4, 2)), 0.0, 3), {}, "dt=0.0 must be"),
        ((np.zeros((4, 3)), np.zeros((4, 2)), 0.1, -1), {}, "steps=-1"),
        ((np.zeros((4, 3)), np.zeros((4, 2)), 0.1, 3), {"method": "rk45"}, "rk4 or euler"),
        ((np.zeros((4, 3)), np.zeros((4, 2)), 0.1, 3), {"engine": "gpu"}, "unknown engine"),
        ((np.zeros((4, 3)), np.zeros((4, 2)), 0.1, 3), {"threads": 0}, "threads=0 must be a whole number"),
        ((np.zeros((4, 3)), np.zeros((4, 2)), 0.1, 3), {"threads": 2.0}, "threads=2.0 must be"),
        ((np.zeros((4, 3)), np.zeros((4, 2)), 0.1, 3), {"threads": True}, "threads=True must be"),
    ]:
        with pytest.raises(SimulationError, match=message):
            propagate(m, *args, **kwargs)


@pytest.mark.skipif(not HAS_CC, reason="no working C compiler")
@pytest.mark.parametrize("per_step", [False, True])
def test_the_native_path_gives_the_same_bits_on_any_number_of_threads(per_step):
    X0, U = _bart_states(301, seed=3)
    if per_step:
        U = np.repeat(U[:, None, :], 25, axis=1) * np.linspace(1.0, -1.0, 25)[None, :, None]
    alone = propagate(model(BART), X0, U, 0.02, 25, engine="native", threads=1, trajectory=True)
    assert np.isfinite(alone).all() and len({row.tobytes() for row in alone[:, -1]}) == 301  # every row its own
    for threads in (2, 3, 7, 1000):  # more threads than rows: one row each at most
        split = propagate(model(BART), X0, U, 0.02, 25, engine="native", threads=threads, trajectory=True)
        np.testing.assert_array_equal(split, alone)
    chunked = propagate(model(BART), X0, U, 0.02, 25, engine="native", threads=3, progress=True)
    np.testing.assert_array_equal(chunked, alone[:, -1])


def test_a_large_batch_runs_on_the_processors_available(monkeypatch):
    monkeypatch.setattr(native.os, "sched_getaffinity", lambda pid: {0, 1, 2, 3}, raising=False)
    assert native.batch_threads(10_000, 1000) == 4
    assert native.batch_threads(100, 10_000) == 1  # 64 rows a thread at least
    assert native.batch_threads(1000, 100) == 1  # too small a batch to be worth a thread
    assert native.batch_threads(256, 1000) == 4
    monkeypatch.setattr(native.os, "sched_getaffinity", lambda pid: {0}, raising=False)
    assert native.batch_threads(10_000, 1000) == 1


JUNK = [None, True, 0, -0.0, math.nan, math.inf, -1, 2.5, "x", "", [], [1.0], {}, {"a": 1}, b"x", object()]
VALID = {
    "X0": [np.zeros((4, 3)), [[0.0, 0.0, 0.1]], np.zeros(3), np.zeros((0, 3))],
    "U": [np.ones((4, 2)), np.ones(2), np.ones((4, 5, 2))],
    "dt": [0.1, 1],
    "steps": [5, 0],
    "params": [None, {"L": 0.2}, [0.16, 0.033]],
    "method": ["rk4", "euler"],
    "engine": ["auto", "numpy", "native"],
    "trajectory": [False, True],
    "progress": [None, False],
    "threads": [None, 1, 3],
}


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_any_inputs_give_states_or_a_simulation_error(data):
    """Valid inputs with up to two of them replaced by anything: states or a SimulationError."""
    arguments = {name: data.draw(st.sampled_from(values), label=name) for name, values in VALID.items()}
    for name in data.draw(st.sets(st.sampled_from(list(VALID)), max_size=2), label="replaced"):
        arguments[name] = data.draw(st.sampled_from(JUNK), label=f"{name} replaced by")
    X0, U, dt, steps = (arguments.pop(k) for k in ("X0", "U", "dt", "steps"))
    try:
        X = propagate(model(DIFF_DRIVE), X0, U, dt, steps, **arguments)
    except SimulationError as error:
        assert str(error)
    else:
        assert X.shape[-1] == 3 and X.dtype == float


@pytest.mark.parametrize("engine", ENGINES)
def test_run_params_give_each_state_its_own_parameters(engine):
    """A Monte Carlo's draws: each row of run_params is that state's parameters, as if it were
    propagated alone with them (the same bits), in one call."""
    m = model(DIFF_DRIVE)
    rng = np.random.default_rng(3)
    P = np.column_stack([rng.uniform(0.1, 0.2, 40), rng.uniform(0.03, 0.036, 40)])  # L, r
    P[5] = P[4]  # two states sharing a row
    X0 = np.column_stack([rng.normal(size=(40, 2)), rng.uniform(-3, 3, 40)])
    U = rng.uniform(-6, 6, (40, 25, 2))
    together = propagate(m, X0, U, 0.05, 25, run_params=P, engine=engine, trajectory=True)
    for i in range(40):
        alone = propagate(
            m, X0[i : i + 1], U[i : i + 1], 0.05, 25, params=P[i].tolist(), engine=engine, trajectory=True
        )
        np.testing.assert_array_equal(together[i], alone[0])
    assert np.ptp(together[:, -1, 0]) > 0.1  # the parameters differ in effect


def test_run_params_are_bound_by_the_parameters_limits_and_shape():
    m = model(DIFF_DRIVE.replace("L = 0.16, r = 0.033", "L = 0.16, r = 0.033 in [0.01, 0.3]"))
    X0, U = np.zeros((3, 3)), np.ones((3, 2))
    good = np.array([[0.16, 0.033]] * 3)
    with pytest.raises(SimulationError, match=r"run_params must have shape \(3, 2\)"):
        propagate(m, X0, U, 0.1, 1, run_params=good[:2], engine="numpy")
    bad = good.copy()
    bad[2, 1] = 0.5  # r in [0.01, 0.3]
    with pytest.raises(SimulationError, match=r"run_params\[2\]: 0.5 is outside the limits \[0.01, 0.3\] of `r`"):
        propagate(m, X0, U, 0.1, 1, run_params=bad, engine="numpy")
    with pytest.raises(SimulationError, match="not both"):
        propagate(m, X0, U, 0.1, 1, params={"r": 0.03}, run_params=good, engine="numpy")
