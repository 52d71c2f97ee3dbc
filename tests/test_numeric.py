"""The numeric Python API: f, batched f, Jacobians and projection on NumPy arrays."""

from __future__ import annotations

from pathlib import Path

import dcml
import dcml.numeric
import numpy as np
import pytest
from test_codegen_harness import assert_close, central_differences, reference_f, reference_projection

ROOT = Path(__file__).resolve().parents[1]
PARAMS = {"tt_wheel_half_axis": 0.2, "tt_wheel_radius": 0.05, "tt_steer_offset": 0.03}


@pytest.fixture(scope="module")
def bart():
    model = dcml.load(ROOT / "examples" / "listing4-bart.dcml").model("Bart")
    return model, dcml.numeric.compile(model, params=PARAMS)


def test_single_state_matches_the_reference(bart):
    model, sys = bart
    rng = np.random.default_rng(1)
    p = [PARAMS[n] for n in sys.parameters]
    for _ in range(5):
        x, u = rng.uniform(-1, 1, 9), rng.uniform(-1, 1, 4)
        assert_close(sys.f(x, u), reference_f(model, p, u, x))
        assert_close(sys.project(x), reference_projection(model, p, u, x))
        assert_close(sys.jac_x(x, u), central_differences(lambda y, u=u: sys.f(y, u), x), tol=1e-6)
        assert_close(sys.jac_u(x, u), central_differences(lambda v, x=x: sys.f(x, v), u), tol=1e-6)


def test_batches_match_single_evaluations(bart):
    _, sys = bart
    rng = np.random.default_rng(2)
    X, U = rng.uniform(-1, 1, (50, 9)), rng.uniform(-1, 1, (50, 4))
    f, jx, ju = sys.f(X, U), sys.jac_x(X, U), sys.jac_u(X, U)
    assert f.shape == (50, 9) and jx.shape == (50, 9, 9) and ju.shape == (50, 9, 4)
    for i in (0, 17, 49):
        assert_close(f[i], sys.f(X[i], U[i]))
        assert_close(jx[i], sys.jac_x(X[i], U[i]))
        assert_close(ju[i], sys.jac_u(X[i], U[i]))
    # one action for every state broadcasts
    assert_close(sys.f(X, U[0]), np.array([sys.f(x, U[0]) for x in X]))
    assert sys.project(X).shape == (50, 9)


def test_large_batches_are_computed_in_blocks(bart):
    # More states than one block of every kernel (at most 16384 states), broadcasting across blocks.
    _, sys = bart
    rng = np.random.default_rng(3)
    N = 20_000
    X, U = rng.uniform(-1, 1, (N, 9)), rng.uniform(-1, 1, (N, 4))
    f, jx, ju, pr = sys.f(X, U), sys.jac_x(X, U), sys.jac_u(X, U), sys.project(X, U)
    assert f.flags.c_contiguous and jx.shape == (N, 9, 9) and ju.shape == (N, 9, 4) and pr.shape == (N, 9)
    for i in (0, 1023, 1024, 8191, 8192, 16383, 16384, N - 1):
        assert_close(f[i], sys.f(X[i], U[i]))
        assert_close(jx[i], sys.jac_x(X[i], U[i]))
        assert_close(ju[i], sys.jac_u(X[i], U[i]))
        assert_close(pr[i], sys.project(X[i], U[i]))
    assert_close(sys.f(X, U[0])[12_345], sys.f(X[12_345], U[0]))
    assert_close(sys.f(X[0], U)[12_345], sys.f(X[0], U[12_345]))
    assert_close(sys.f(X[None, 0], U)[12_345], sys.f(X[0], U[12_345]))
    assert_close(sys.f(X.reshape(N // 2, 2, 9), U.reshape(N // 2, 2, 4)).reshape(N, 9), f)


def test_parameters_by_name_or_order(bart):
    model, sys = bart
    same = dcml.numeric.compile(model, [PARAMS[n] for n in sys.parameters])
    x, u = np.linspace(-1, 1, 9), np.ones(4)
    assert_close(same.f(x, u), sys.f(x, u))
    other = sys.with_params({**PARAMS, "tt_wheel_radius": 0.1})
    assert not np.allclose(other.f(x, u), sys.f(x, u))
    with pytest.raises(ValueError, match="needs a value"):
        dcml.numeric.compile(model, {"tt_wheel_radius": 1.0})
    with pytest.raises(ValueError, match="no parameter"):
        dcml.numeric.compile(model, {**PARAMS, "mass": 1.0})
    with pytest.raises(ValueError, match="shape"):
        sys.f(np.zeros(3), u)


def test_ode_for_solve_ivp(bart):
    from scipy.integrate import solve_ivp

    _, sys = bart
    u = [1.0, 2.0, 1.5, -0.5]
    x0 = sys.project(np.array([0, 0, 0, 0.25, 0.1, 0.3, -0.25, -0.1, -0.2]))
    fun, jac = sys.ode(u)
    sol = solve_ivp(fun, (0, 1), x0, method="Radau", jac=jac, rtol=1e-10, atol=1e-12)
    assert sol.success
    end = sol.y[:, -1]
    assert np.abs(end[:2] - sys.project(end)[:2]).max() < 1e-7


# -- IEEE arithmetic in every path ----------------------------------------------------------
ZERO = """BEGIN Z
ACTION : a;
PARAM : k;
CONFIG : x, v, s, w;
d(x) = a / k + x / k;
d(v) = log(k) + a;
d(s) = sqrt(x - 2) + exp(x * 1000);
w = x / k;
END;
"""


def _generated_z():
    from dcml import codegen

    (text,) = codegen.generate(dcml.loads(ZERO), "python").values()
    module: dict = {}
    exec(compile(text, "Z.py", "exec"), module)
    return module["Z"](parameters=[0.0], action=[1.0])


def test_a_zero_parameter_gives_inf_and_nan_in_every_path():
    """k = 0 divides twice (a common subexpression 1/k of parameters alone), log(0), sqrt of a
    negative and an overflowing exp: the generated scalar and batched methods and dcml.numeric
    all give NumPy's inf/NaN, with its RuntimeWarning, never ZeroDivisionError or ValueError."""
    model = _generated_z()
    state = [1.0, 0.5, 0.5, 0.5]
    with pytest.warns(RuntimeWarning):
        batch = model.rhs_batch(np.array([state, state]))
    with pytest.warns(RuntimeWarning):
        scalar = np.array(model.rhs(0.0, state))
    sys = dcml.numeric.compile(dcml.loads(ZERO).model(), [0.0])
    with pytest.warns(RuntimeWarning):
        numeric_one = sys.f(np.array(state), [1.0])
    with pytest.warns(RuntimeWarning):
        numeric_many = sys.f(np.array([state, state]), [1.0])
    expected = [np.inf, -np.inf, np.nan, np.inf]
    for got in (batch[0], batch[1], scalar, numeric_one, numeric_many[0]):
        np.testing.assert_array_equal(got, expected)
    with pytest.warns(RuntimeWarning):
        jac = np.array(model.jac(0.0, state))
    with pytest.warns(RuntimeWarning):
        jac_batch = model.jac_batch(np.array(state))
    np.testing.assert_array_equal(jac, jac_batch)
    with pytest.warns(RuntimeWarning):
        assert np.isinf(model.project(state)[3]) and np.isinf(model.project_batch(np.array(state))[3])
    # a state of the wrong length is still an error, with the batched path's message
    with pytest.raises(ValueError, match="shape"):
        model.rhs(0.0, [1.0])


def test_ieee_values_agree_with_the_batched_path_where_math_is_defined():
    model = _generated_z()
    model.set_parameters([2.0])
    state = [3.0, 0.5, 0.5, 0.5]
    with np.errstate(over="ignore"):
        np.testing.assert_array_equal(np.array(model.rhs(0.0, state)), model.rhs_batch(np.array(state)))
