"""The time-varying LQR against the textbook case: the unicycle driving a straight line at constant
speed. Its RK4 step linearizes to the known matrices, and far from the horizon the backward Riccati
pass reaches the time-invariant problem's solution, SciPy's `solve_discrete_are`."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from dcml.control import lqr, reference

from .helpers import compiled

V, DT = 0.5, 0.1


@pytest.fixture(scope="module")
def unicycle():
    return compiled("unicycle.dcml", "Unicycle")


def straight(unicycle, seconds: float, heading: float = 0.0):
    return reference.from_controls(unicycle, [0.0, 0.0, heading], [([V, 0.0], seconds)], DT, substeps=1)


def test_the_straight_line_linearizes_to_the_textbook_matrices(unicycle):
    """x' = v cos θ, y' = v sin θ, θ' = ω along θ = 0: A = [[1, 0, 0], [0, 1, v h], [0, 0, 1]], and
    B's ω column is RK4's h²v/2 on y (θ turns during the step) and h on θ."""
    A, B = lqr.linearize(unicycle, straight(unicycle, 2.0))
    h = DT
    np.testing.assert_allclose(A, np.broadcast_to([[1, 0, 0], [0, 1, V * h], [0, 0, 1]], A.shape), atol=1e-15)
    np.testing.assert_allclose(B, np.broadcast_to([[h, 0], [0, h * h * V / 2], [0, h]], B.shape), atol=1e-15)


def test_far_from_the_horizon_the_gains_are_the_time_invariant_riccati_solution(unicycle):
    ref = straight(unicycle, 60.0)
    w = lqr.weights(unicycle, ref, Q={"x": 1.0, "y": 2.0, "theta": 0.5}, R={"v": 0.1, "omega": 0.2})
    law = lqr.tracking_law(unicycle, ref, w)
    A, B = lqr.linearize(unicycle, ref)
    Q, R = np.diag(w.Q), np.diag(w.R)
    P = scipy.linalg.solve_discrete_are(A[0], B[0], Q, R)
    K = np.linalg.solve(R + B[0].T @ P @ B[0], B[0].T @ P @ A[0])
    assert law.gains.shape == (600, 2, 3)
    assert np.abs(law.gains[0] - K).max() <= 1e-9
    assert np.abs(law.gains[300] - K).max() <= 1e-9
    # near the horizon the gains are those of the short remaining cost, not the stationary ones
    assert np.abs(law.gains[-1] - K).max() > 1e-3
    _, Ps = lqr.riccati(A, B, Q, R, np.diag(w.Q_f))
    assert np.abs(Ps[0] - P).max() <= 1e-9 * np.abs(P).max()
    assert np.allclose(Ps, np.swapaxes(Ps, 1, 2), rtol=0, atol=0)  # symmetric to the bit


def test_a_line_at_any_heading_has_the_rotated_gains(unicycle):
    """The same line at 3 rad: the gains are those at 0 with the position error rotated into the line's frame."""
    w = {"Q": {"x": 1.0, "y": 1.0}, "R": {"v": 0.1, "omega": 0.1}}
    at0 = lqr.tracking_law(unicycle, ref0 := straight(unicycle, 20.0), lqr.weights(unicycle, ref0, **w))
    at3 = lqr.tracking_law(unicycle, ref3 := straight(unicycle, 20.0, 3.0), lqr.weights(unicycle, ref3, **w))
    c, s = np.cos(3.0), np.sin(3.0)
    rotate = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])  # world error -> the line's frame
    np.testing.assert_allclose(at3.gains[0], at0.gains[0] @ rotate, atol=1e-9)


def test_bryson_defaults_divide_by_the_limits_and_the_reference_span(unicycle):
    ref = straight(unicycle, 10.0)
    w = lqr.weights(unicycle, ref)
    # v in [-1, 1], omega in [-2, 2]; theta periodic (2π); x spans 5 m; y stays 0: a tenth of x's span
    np.testing.assert_allclose(w.R, [1 / 4, 1 / 16])
    np.testing.assert_allclose(w.Q, [1 / 25, 1 / 0.25, 1 / (2 * np.pi) ** 2])
    np.testing.assert_allclose(w.Q_f, w.Q)
    given = lqr.weights(unicycle, ref, Q={"y": 3.0}, Q_f={"x": 7.0})
    assert given.Q[1] == 3.0 and given.Q_f[1] == 3.0 and given.Q_f[0] == 7.0
    with pytest.raises(lqr.WeightError, match="`z` is not one of the model's configurations"):
        lqr.weights(unicycle, ref, Q={"z": 1.0})
    with pytest.raises(lqr.WeightError, match="must be a finite number > 0"):
        lqr.weights(unicycle, ref, R={"v": 0.0})


def test_algebraic_configurations_get_zero_gain_columns_and_their_weights_count():
    """BART: x, y, theta are computed from the units; their columns are zero, and weighing the body's
    centre (x, y) changes the gains on the units' positions."""
    bart = compiled("bart.dcml", "Bart")
    start = bart.project(np.array([0, 0, 0, 0.25, 0, 0, -0.25, 0, 0.0]))
    ref = reference.from_controls(bart, start, [([5.0, 5.0, 5.0, 5.0], 6.0)], 0.1, 4)
    plain = lqr.tracking_law(bart, ref, lqr.weights(bart, ref, Q={"x": 0.0, "y": 0.0, "theta": 0.0}))
    centre = lqr.tracking_law(bart, ref, lqr.weights(bart, ref, Q={"x": 50.0, "y": 50.0, "theta": 0.0}))
    for law in (plain, centre):
        assert np.all(law.gains[:, :, [0, 1, 2]] == 0)
        assert np.abs(law.gains[:, :, 3:]).max() > 0
    assert np.abs(centre.gains[0] - plain.gains[0]).max() > 1e-3
