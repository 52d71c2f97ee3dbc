"""The tracking law's contract (dcml.control.law): wrapped errors, saturation, the hold past the end, shapes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dcml.control.law import TrackingLaw


def law(**overrides) -> TrackingLaw:
    """x and a heading th (period 2π), one action u in [-1, 1], two steps of 0.1 s; gains [1, 2] then [3, 4]."""
    values = {
        "model_name": "M",
        "config_names": ("x", "th"),
        "action_names": ("u",),
        "t0": 1.0,
        "dt": 0.1,
        "x_ref": np.array([[0.0, 0.0], [1.0, 3.0], [2.0, -3.0]]),
        "u_ref": np.array([[0.5], [0.25]]),
        "gains": np.array([[[1.0, 2.0]], [[3.0, 4.0]]]),
        "periods": np.array([0.0, 2 * math.pi]),
        "u_low": np.array([-1.0]),
        "u_high": np.array([1.0]),
    }
    return TrackingLaw(**(values | overrides))


def test_a_heading_error_across_pi_is_the_short_way_and_a_plain_one_is_not_wrapped():
    e = law().error(2, np.array([[9.0, 3.0], [2.0, -3.0]]))
    assert e[0, 0] == pytest.approx(7.0)  # x is not periodic: 7 m stays 7 m
    assert e[0, 1] == pytest.approx(6.0 - 2 * math.pi)  # 3 − (−3) = 6 rad is −0.28 rad the short way
    assert e[1] == pytest.approx([0.0, 0.0])


def test_actions_are_the_reference_minus_the_gain_times_the_error_within_the_limits():
    control = law()
    assert control.actions(0, np.array([0.1, 0.05])) == pytest.approx([0.5 - (0.1 + 2 * 0.05)])
    assert control.actions(0, np.array([-5.0, 0.0])) == pytest.approx([1.0])  # saturated at the upper limit
    assert control.actions(1, np.array([[1.0, 3.5], [1.0, 3.0]])) == pytest.approx(np.array([[-1.0], [0.25]]))


def test_past_the_end_the_last_gain_holds_with_the_final_reference_state():
    control = law()
    at_end = control.actions(7, np.array([2.1, -3.0]))
    assert at_end == pytest.approx([0.25 - 3 * 0.1])
    assert control.times == pytest.approx([1.0, 1.1, 1.2])
    assert control.steps == 2


@pytest.mark.parametrize(
    ("field", "value"),
    [("gains", np.zeros((2, 2, 2))), ("x_ref", np.zeros((2, 2))), ("periods", np.zeros(3))],
)
def test_a_law_of_the_wrong_shape_is_refused_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"TrackingLaw.{field} must have shape"):
        law(**{field: value})
