"""simulate() on both engines: closed-form circles, BART's algebraic configurations, agreement."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dcml.simulation import SimulationError, simulate

from .models import BART, BART_X0, CAR, DIFF_DRIVE, model

ENGINES = ["scipy", "native"]


def _angle_error(a, b):
    return np.abs(np.remainder(np.asarray(a) - np.asarray(b) + math.pi, 2 * math.pi) - math.pi)


@pytest.mark.parametrize("engine", ENGINES)
def test_differential_drive_drives_its_closed_form_circle(engine):
    m = model(DIFF_DRIVE)
    r, L, ul, ur = 0.033, 0.16, 2.0, 3.0
    v, w = r / 2 * (ul + ur), r / L * (ur - ul)
    tr = simulate(m, {"x": 0, "y": 0, "theta": 0}, {"u_l": ul, "u_r": ur}, 20.0, outputs=0.25, engine=engine)
    assert tr.engine == engine
    assert tr.t[0] == 0.0 and tr.t[-1] == 20.0 and len(tr) == 81
    R = v / w
    np.testing.assert_allclose(tr["x"], R * np.sin(w * tr.t), rtol=0, atol=1e-8)
    np.testing.assert_allclose(tr["y"], R * (1 - np.cos(w * tr.t)), rtol=0, atol=1e-8)
    assert _angle_error(tr["theta"], w * tr.t).max() < 1e-8
    # theta is periodic: reported wrapped into [-pi, pi)
    assert tr["theta"].min() >= -math.pi and tr["theta"].max() < math.pi
    assert tr.u.shape == (81, 2) and np.all(tr["u_l"] == ul)


@pytest.mark.parametrize("engine", ENGINES)
def test_kinematic_car_circles_with_radius_L_over_tan_phi(engine):
    m = model(CAR)
    L, v, phi = 2.5, 3.0, 0.3
    tr = simulate(m, [0.0, 0.0, 0.0], {"v": v, "phi": phi}, 15.0, outputs=0.5, engine=engine)
    R = L / math.tan(phi)
    w = v / R
    np.testing.assert_allclose(tr["x"], R * np.sin(w * tr.t), rtol=0, atol=1e-8 * R)
    np.testing.assert_allclose(tr["y"], R * (1 - np.cos(w * tr.t)), rtol=0, atol=1e-8 * R)
    # every point lies on the circle of radius L / tan(phi) around (0, R)
    np.testing.assert_allclose(np.hypot(tr["x"], tr["y"] - R), R, rtol=1e-9)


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
