"""Actions: constants, schedules (the integrator restarted at each switch), DCML expressions of t and
of the configurations — parsed by the core's parser, never eval'd — and their errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dcml.simulation import Actions, SimulationError, native, simulate
from dcml.simulation.exprs import evaluate, parse

from .models import CAR, DIFF_DRIVE, model

ENGINES = ["scipy", pytest.param("native", marks=pytest.mark.skipif(native.unavailable() is not None, reason="no cc"))]
R, L = 0.033, 0.16


@pytest.mark.parametrize("engine", ENGINES)
def test_a_schedule_switches_exactly_and_restarts_the_integrator(engine):
    """Straight ahead for 5 s, then turning in place: the closed form has a corner at t = 5 that an
    integrator stepping across the switch would round off."""
    m = model(DIFF_DRIVE)
    schedule = [(5.0, {"u_l": 2.0, "u_r": 2.0}), (math.inf, {"u_l": -1.0, "u_r": 1.0})]
    tr = simulate(m, [0, 0, 0], schedule, 8.0, engine=engine)
    assert 5.0 in tr.t.tolist()  # a step ends on the switch
    at = tr.t.tolist().index(5.0)
    assert tr["u_l"][at - 1] == 2.0 and tr["u_l"][at] == -1.0  # the new segment holds from the switch
    x_end = R * 2.0 * 5.0
    assert tr.final["x"] == pytest.approx(x_end, abs=1e-12) and abs(tr.final["y"]) < 1e-12
    assert tr.final["theta"] == pytest.approx(2 * R / L * 3.0, abs=1e-9)
    turning = tr.t >= 5.0
    np.testing.assert_allclose(tr["x"][turning], x_end, atol=1e-12)


def test_a_schedule_that_ends_early_or_goes_back_is_refused():
    m = model(DIFF_DRIVE)
    with pytest.raises(SimulationError, match="ends at t=5, before t_end=8: extend its last segment"):
        simulate(m, [0, 0, 0], [(5.0, {"u_l": 1, "u_r": 1})], 8.0)
    with pytest.raises(SimulationError, match="segment 2: until_t=3 must be later"):
        Actions.parse(m, [(5.0, {"u_l": 1, "u_r": 1}), (3.0, {"u_l": 1, "u_r": 1})])
    with pytest.raises(SimulationError, match="segment 1: write it as"):
        Actions.parse(m, [(5.0, 1.0)])


@pytest.mark.parametrize("engine", ENGINES)
def test_an_expression_of_t_drives_the_closed_form(engine):
    """u_l = u_r = 2 + sin(t): straight ahead, x = r (2t + 1 - cos t)."""
    m = model(DIFF_DRIVE)
    tr = simulate(
        m, [0, 0, 0], {"u_l": "2 + sin(t)", "u_r": "2 + sin(t)"}, 10.0, outputs=0.5, engine=engine, rtol=1e-11
    )
    np.testing.assert_allclose(tr["x"], R * (2 * tr.t + 1 - np.cos(tr.t)), rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr["u_l"], 2 + np.sin(tr.t), rtol=0, atol=1e-15)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_feedback_law_reads_the_configurations_and_parameters(engine):
    """The car steers back to the x axis: phi = -(y / L + theta), clipped (L a parameter); the recorded action
    is the law evaluated on the recorded state."""
    m = model(CAR)
    tr = simulate(m, [0.0, 1.0, 0.0], {"v": 1.0, "phi": "max(-0.5, min(0.5, -(y / L + theta)))"}, 30.0, engine=engine)
    np.testing.assert_allclose(tr["phi"], np.clip(-(tr["y"] / 2.5 + tr["theta"]), -0.5, 0.5), atol=1e-15)
    assert abs(tr.final["y"]) < 0.05


def test_both_engines_agree_on_a_law_of_the_state():
    if native.unavailable() is not None:
        pytest.skip("no cc")
    m = model(CAR)
    a = {"v": "1 + 0.5 * cos(t)", "phi": "-0.3 * sin(theta) - 0.1 * y"}
    one = simulate(m, [0.0, 1.0, 0.3], a, 20.0, outputs=1.0, engine="native")
    two = simulate(m, [0.0, 1.0, 0.3], a, 20.0, outputs=1.0, engine="scipy")
    np.testing.assert_allclose(one.y, two.y, atol=1e-8)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"u_l": 1}, "give a value for `u_r`"),
        ({"u_l": 1, "u_r": 1, "ur": 2}, "no action `ur` \\(did you mean `u_r`\\?\\)"),
        ({"u_l": 1, "u_r": "2 +"}, "`u_r` = `2 \\+` is not a DCML expression"),
        ({"u_l": 1, "u_r": "1; x = 2"}, "is not a DCML expression"),
        ({"u_l": 1, "u_r": "__import__('os').system('true')"}, "unexpected character"),
        ({"u_l": 1, "u_r": "sine(t)"}, "unknown function `sine`"),
        ({"u_l": 1, "u_r": "atan2(t)"}, "`atan2` takes 2 argument"),
        ({"u_l": 1, "u_r": "thta * 2"}, "reads `thta` \\(did you mean `theta`\\?\\)"),
        ({"u_l": 1, "u_r": "d(theta)"}, "only values, not derivatives"),
        ({"u_l": 1, "u_r": True}, "must be a number"),
        ({"u_l": 1, "u_r": math.nan}, "not a finite number"),
        ("fast", "actions must be a mapping"),
    ],
)
def test_bad_actions_are_named_with_the_fix(spec, message):
    with pytest.raises(SimulationError, match=message):
        Actions.parse(model(DIFF_DRIVE), spec)


def test_expressions_use_the_core_parser_and_ieee_arithmetic():
    assert evaluate(parse("2 ^ 3 ^ 2"), {}) == 2.0**9  # right-associative, as in DCML
    assert evaluate(parse("-x ^ 2"), {"x": 3.0}) == -9.0  # unary minus binds looser than ^
    assert evaluate(parse("atan2(1, 0) + pi"), {}) == pytest.approx(1.5 * math.pi)
    assert math.isnan(evaluate(parse("sqrt(-1)"), {}))  # NaN, as the C engine gives, not an exception
    assert evaluate(parse("1 / 0"), {}) == math.inf
    assert evaluate(parse("sign(-2) + abs(-3) + min(1, 2) + max(1, 2) + hypot(3, 4)"), {}) == 10.0


def test_describe_says_what_the_actions_are():
    acts = Actions.parse(model(DIFF_DRIVE), [(5, {"u_l": 1, "u_r": "sin(t)"}), (math.inf, {"u_l": 0, "u_r": 0})])
    assert acts.describe() == "until t=5: u_l=1, u_r=sin(t); u_l=0, u_r=0"
