"""simulate() on both engines: closed-form circles, BART's algebraic configurations, agreement."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from dcml.simulation import SimulationError, propagate, simulate

from .models import BART, BART_X0, CAR, DIFF_DRIVE, model

ENGINES = ["scipy", "native"]
#: Outputs from the interpolant (dense, the default) or with a step landing on each (landing). Landing
#: keeps each output as accurate as the tolerances; RK45's quartic interpolant between the few long steps
#: a smooth arc takes is within 10x that (as SciPy's own with t_eval: the engines give the same bits).
DENSE = pytest.mark.parametrize(("dense", "slack"), [(True, 10.0), (False, 1.0)], ids=["dense", "landing"])


def _angle_error(a, b):
    return np.abs(np.remainder(np.asarray(a) - np.asarray(b) + math.pi, 2 * math.pi) - math.pi)


@pytest.mark.parametrize("engine", ENGINES)
@DENSE
def test_differential_drive_drives_its_closed_form_circle(engine, dense, slack):
    m = model(DIFF_DRIVE)
    r, L, ul, ur = 0.033, 0.16, 2.0, 3.0
    v, w = r / 2 * (ul + ur), r / L * (ur - ul)
    x0, u = {"x": 0, "y": 0, "theta": 0}, {"u_l": ul, "u_r": ur}
    tr = simulate(m, x0, u, 20.0, outputs=0.25, engine=engine, dense=dense)
    assert tr.engine == engine
    assert tr.t[0] == 0.0 and tr.t[-1] == 20.0 and len(tr) == 81
    R = v / w
    np.testing.assert_allclose(tr["x"], R * np.sin(w * tr.t), rtol=0, atol=1e-8 * slack)
    np.testing.assert_allclose(tr["y"], R * (1 - np.cos(w * tr.t)), rtol=0, atol=1e-8 * slack)
    assert _angle_error(tr["theta"], w * tr.t).max() < 1e-8 * slack
    # theta is periodic: reported wrapped into [-pi, pi)
    assert tr["theta"].min() >= -math.pi and tr["theta"].max() < math.pi
    assert tr.u.shape == (81, 2) and np.all(tr["u_l"] == ul)


@pytest.mark.parametrize("engine", ENGINES)
@DENSE
def test_kinematic_car_circles_with_radius_L_over_tan_phi(engine, dense, slack):
    m = model(CAR)
    L, v, phi = 2.5, 3.0, 0.3
    tr = simulate(m, [0.0, 0.0, 0.0], {"v": v, "phi": phi}, 15.0, outputs=0.5, engine=engine, dense=dense)
    R = L / math.tan(phi)
    w = v / R
    np.testing.assert_allclose(tr["x"], R * np.sin(w * tr.t), rtol=0, atol=1e-8 * R * slack)
    np.testing.assert_allclose(tr["y"], R * (1 - np.cos(w * tr.t)), rtol=0, atol=1e-8 * R * slack)
    # every point lies on the circle of radius L / tan(phi) around (0, R)
    np.testing.assert_allclose(np.hypot(tr["x"], tr["y"] - R), R, rtol=1e-9 * slack)


@pytest.mark.parametrize("engine", ENGINES)
def test_bart_algebraic_configurations_equal_their_definitions_all_along(engine):
    m = model(BART)
    actions = {"left_f_s": 1.0, "right_f_s": 3.0, "left_r_s": 2.0, "right_r_s": "2 + sin(t)"}
    tr = simulate(m, BART_X0, actions, 10.0, engine=engine)
    assert len(tr) > 10
    np.testing.assert_allclose(tr["x"], (tr["x_front"] + tr["x_rear"]) / 2, rtol=0, atol=1e-15)
    np.testing.assert_allclose(tr["y"], (tr["y_front"] + tr["y_rear"]) / 2, rtol=0, atol=1e-15)
    theta = np.arctan2(tr["y_front"] - tr["y_rear"], tr["x_front"] - tr["x_rear"]) + math.pi / 4
    assert _angle_error(tr["theta"], theta).max() < 1e-12


def test_the_scipy_methods_agree_and_the_implicit_ones_get_the_jacobian():
    m = model(BART)
    actions = {"left_f_s": 1.0, "right_f_s": 3.0, "left_r_s": 2.0, "right_r_s": 2.5}
    finals = {
        method: simulate(m, BART_X0, actions, 5.0, method=method, engine="scipy", rtol=1e-10, atol=1e-12).final
        for method in ("RK45", "DOP853", "LSODA", "Radau", "BDF")
    }
    reference = finals["DOP853"]
    for method, final in finals.items():
        for name in ("x_front", "y_front", "x_rear", "y_rear"):
            assert abs(final[name] - reference[name]) < 1e-6, (method, name)


def test_a_missing_parameter_is_named():
    text = DIFF_DRIVE.replace("L = 0.16", "L")
    with pytest.raises(SimulationError, match="needs a value for 'L'"):
        simulate(model(text), [0, 0, 0], {"u_l": 1, "u_r": 1}, 1.0, engine="scipy")
    tr = simulate(model(text), [0, 0, 0], {"u_l": 1, "u_r": 1}, 1.0, engine="scipy", params={"L": 0.2})
    assert tr.final["x"] == pytest.approx(0.033)


# -- outputs, initial states, CSV ---------------------------------------------------------------------


@pytest.mark.parametrize("engine", ENGINES)
@DENSE
def test_outputs_at_requested_times_are_as_accurate_as_the_tolerance(engine, dense, slack):
    m = model(DIFF_DRIVE)
    times = [0.0, 0.37, 1.0, 2.5, 7.123, 12.0]
    u = {"u_l": 2.0, "u_r": 3.0}
    tr = simulate(m, [0, 0, 0], u, 12.0, outputs=times, engine=engine, rtol=1e-10, dense=dense)
    assert tr.t.tolist() == times
    v, w = 0.033 / 2 * 5, 0.033 / 0.16
    np.testing.assert_allclose(tr["x"], v / w * np.sin(w * tr.t), rtol=0, atol=1e-10 * slack)
    later = simulate(m, [0, 0, 0], {"u_l": 2.0, "u_r": 3.0}, 12.0, outputs=[1.0, 12.0], engine=engine)
    assert later.t.tolist() == [1.0, 12.0]  # no row at 0 unless asked for


def test_algebraic_configurations_in_x0_are_computed_and_checked():
    m = model(BART)
    actions = {"left_f_s": 0, "right_f_s": 0, "left_r_s": 0, "right_r_s": 0}
    tr = simulate(m, {**BART_X0, "x": 0.0, "theta": math.pi / 4}, actions, 1.0, engine="scipy")
    assert tr.y[0, :3].tolist() == pytest.approx([0.0, 0.0, math.pi / 4])
    with pytest.raises(
        SimulationError, match=r"^x0: 0\.3 disagrees with 0\.78539816339744\d+, the value Bart's equation for `theta`"
    ) as error:
        simulate(m, {**BART_X0, "theta": 0.3}, actions, 1.0, engine="scipy")
    assert error.value.equation == "theta"
    with pytest.raises(SimulationError, match=r"x0: missing: .*; give `phi_rear` a value"):
        simulate(m, {k: v for k, v in BART_X0.items() if k != "phi_rear"}, actions, 1.0)
    with pytest.raises(SimulationError, match="did you mean `x_front`"):
        simulate(m, {**BART_X0, "x_frnt": 1.0}, actions, 1.0)
    with pytest.raises(SimulationError, match="6 differential configurations"):
        simulate(m, [0.0] * 9, actions, 1.0)


def test_bad_arguments_are_one_line_errors():
    m = model(DIFF_DRIVE)
    a = {"u_l": 1, "u_r": 1}
    for kwargs, message in [
        ({"t_end": 0}, "t_end=0 must be > 0"),
        ({"t_end": 1, "rtol": 2}, "rtol=2 is out of range"),
        ({"t_end": 1, "atol": 0}, "atol=0 is out of range"),
        ({"t_end": 1, "method": "rk45"}, "did you mean `RK45`"),
        ({"t_end": 1, "method": "RK4"}, "RK4 takes a fixed step"),
        ({"t_end": 1, "outputs": [0.5, 0.2]}, "increasing"),
        ({"t_end": 1, "engine": "fast"}, "unknown engine"),
        ({"t_end": 1, "method": "BDF", "engine": "native"}, "native engine has RK45, DOP853, RK4, not BDF"),
        ({"t_end": 1, "outputs": 1e-300}, "the output step 1e-300 gives 1e\\+300 outputs .* more than 5,000,000"),
        ({"t_end": 1e9, "outputs": 1.0, "method": "RK4"}, "gives 1e\\+09 outputs up to t_end=1e\\+09"),
        ({"t_end": 1, "outputs": [0.5] * 5_000_001}, "outputs lists 5,000,001 times, more than 5,000,000"),
    ]:
        with pytest.raises(SimulationError, match=message):
            simulate(m, [0, 0, 0], a, **kwargs)


def test_a_singular_initial_state_names_the_equation():
    m = model(BART)
    together = dict.fromkeys(BART_X0, 0.0)
    with pytest.raises(SimulationError, match="initial state is singular") as error:
        simulate(m, together, {"left_f_s": 1, "right_f_s": 1, "left_r_s": 1, "right_r_s": 1}, 1.0)
    assert error.value.equation == "theta" and error.value.time == 0.0
    assert error.value.state["x_front"] == 0.0


SQRT = """
BEGIN Sqrt
ACTION : v;
CONFIG : s;
VAR : w;
w = sqrt(1 - s);
d(s) = w + v;
END;
"""

BLOWUP = """
BEGIN Blowup
ACTION : v;
CONFIG : s;
d(s) = v * s ^ 2;
END;
"""


@pytest.mark.parametrize("engine", ENGINES)
def test_nan_in_f_stops_the_run_naming_the_equation_found_one_by_one(engine):
    """s reaches 1 at a finite time, then sqrt(1 - s) is NaN: the variable `w` is named (not just
    the derivative that reads it), with the time and the state."""
    with pytest.raises(SimulationError) as error:
        simulate(model(SQRT), {"s": 0.0}, {"v": 1.0}, 5.0, engine=engine)
    e = error.value
    assert e.equation == "w", e.message
    assert 0.5 < e.time < 1.5 and e.state["s"] > 1.0
    assert f"{engine}: the equation `w` gives nan" in e.message and "s=" in e.message


@pytest.mark.parametrize("engine", ENGINES)
def test_a_solution_that_blows_up_stops_the_run(engine):
    with pytest.raises(SimulationError) as error:
        simulate(model(BLOWUP), {"s": 1.0}, {"v": 1.0}, 2.0, engine=engine)
    e = error.value
    assert e.equation == "d(s)" and 0.9 < e.time <= 1.0 + 1e-6, e.message


def test_csv_round_trip_is_exact(tmp_path):
    m = model(BART)
    tr = simulate(m, BART_X0, {"left_f_s": 1, "right_f_s": 3, "left_r_s": 2, "right_r_s": "2 + sin(t)"}, 3.0)
    path = tmp_path / "run.csv"
    tr.to_csv(path)
    header = path.read_text().splitlines()[0].split(",")
    assert header == ["t", *(c.name for c in m.configs), *(a.name for a in m.actions)]
    back = type(tr).from_csv(path, m)
    assert np.array_equal(back.t, tr.t) and np.array_equal(back.y, tr.y) and np.array_equal(back.u, tr.u)
    again = type(tr).from_csv(io.StringIO(path.read_text()), actions=tr.action_names)
    assert again.config_names == tr.config_names and np.array_equal(again.u, tr.u)
    assert back["right_r_s"].tolist() == pytest.approx((2 + np.sin(tr.t)).tolist(), abs=1e-15)
    with pytest.raises(ValueError, match="give the model or the action names"):
        type(tr).from_csv(path)


@pytest.mark.parametrize("method", ["BDF", "Radau", "LSODA"])
def test_an_implicit_method_at_a_point_without_a_jacobian_names_the_entry(method):
    """sqrt(x) at x = 0: f is finite, its derivative is not; an implicit method's LU of such a
    Jacobian raised SciPy's ValueError out of simulate."""
    m = model("BEGIN Root\nACTION : u;\nCONFIG : x, y;\nd(x) = sqrt(x) + u;\nd(y) = x;\nEND;\n")
    try:
        tr = simulate(m, [0.0, 0.0], {"u": 0.0}, 1.0, method=method, engine="scipy")
    except SimulationError as error:
        assert "∂d(x)/∂x is inf at t=0" in error.message and error.equation == "d(x)"
        assert "use an explicit method" in error.message
    else:  # LSODA may start non-stiff (explicit) and never factor the Jacobian: then x stays 0
        assert method == "LSODA" and tr.final["x"] == 0.0
    assert simulate(m, [0.0, 0.0], {"u": 0.0}, 1.0, method="RK45").final["x"] == 0.0


@pytest.mark.parametrize("engine", ENGINES)
def test_sympys_own_abs_from_its_rewrites_is_simulated(engine):
    """(y*y)^abs(y): SymPy rewrites (y^2)^a as its own Abs(y)^(2a) for a real y, which no printer
    knew (an internal error before); it is the language's abs now."""
    m = model("BEGIN P\nACTION : u;\nCONFIG : y, w;\nd(y) = u * (y * y) ^ abs(y);\nw = (y * y) ^ abs(y);\nEND;\n")
    tr = simulate(m, [0.5], {"u": 1.0}, 1.0, outputs=0.25, engine=engine, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(tr["w"], (tr["y"] ** 2) ** np.abs(tr["y"]), rtol=1e-12)
    assert tr["y"][-1] > 1.0


def test_a_model_whose_code_cannot_be_generated_is_a_simulation_error():
    """It checks clean, but the generator finds a division by zero (it raised GenerationError)."""
    m = model("BEGIN Z\nACTION : u;\nPARAM : p = 0.5;\nCONFIG : x;\nd(x) = sin(p / 0) + u;\nEND;\n")
    for engine in ("auto", "scipy"):
        with pytest.raises(SimulationError, match="model `Z` cannot be simulated: division by zero"):
            simulate(m, [0.0], {"u": 1.0}, 1.0, engine=engine)
    with pytest.raises(SimulationError, match="cannot be simulated: division by zero"):
        propagate(m, np.zeros((2, 1)), np.ones((2, 1)), 0.1, 2)
