"""dcml.analysis on textbook systems: the control-affine split, drift, the Lie-bracket ranks depth by
depth, the verdict and the Pfaffian constraints; linearize; the deadline; the facts stage."""

from __future__ import annotations

import math
import random

import pytest
import sympy
from dcml.analysis import AnalysisError, analyze_control, linearize
from dcml.language import Analyzer, facts
from dcml.symbolic import system
from dcml_test_helpers import EXAMPLES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

UNICYCLE = """BEGIN Unicycle
ACTION : v, omega;
CONFIG : x, y, theta;
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = omega;
END;
"""

#: The kinematic bicycle with the steering angle as a configuration and its rate as the action.
BICYCLE = """BEGIN SteeredBicycle
ACTION : v, steer_rate;
PARAM : L = 2.7;
CONFIG : x, y, theta, delta;
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = v / L * tan(delta);
d(delta) = steer_rate;
END;
"""

#: A car (turn rate as an action) pulling a trailer hitched on its rear axle.
CAR_TRAILER = """BEGIN CarTrailer
ACTION : v, omega;
PARAM : L1 = 3;
CONFIG : x, y, theta, theta1;
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = omega;
d(theta1) = v / L1 * sin(theta - theta1);
END;
"""

#: The car with the steering angle as an action: not control-affine.
STEERED_CAR = """BEGIN SteeredCar
ACTION : v, phi;
PARAM : L;
CONFIG : x, y, theta;
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = v / L * tan(phi);
END;
"""

BILINEAR = """BEGIN Bilinear
ACTION : a, b;
CONFIG : x, y;
d(x) = a;
d(y) = a * b;
END;
"""

#: G = (1, 0, y), (0, 1, x) is involutive ([g_a, g_b] = 0): z - x*y stays constant.
INVOLUTIVE = """BEGIN Sheet
ACTION : a, b;
CONFIG : x, y, z;
d(x) = a;
d(y) = b;
d(z) = y * a + x * b;
END;
"""

#: A unicycle with a fourth configuration nothing moves: brackets help, but only up to 3 of 4.
STUCK = """BEGIN Stuck
ACTION : v, omega;
CONFIG : x, y, theta, w;
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = omega;
d(w) = 0;
END;
"""

#: Drift along the only input direction: not accessible.
ALONG = """BEGIN Along
ACTION : u;
CONFIG : x, y;
d(x) = y + u;
d(y) = y + u;
END;
"""


def model_of(text: str, name: str | None = None):
    document = Analyzer().analyze(text)
    assert not any(d.is_error for d in document.diagnostics), document.diagnostics
    return next(m for m in document.models if name in (None, m.name))


def example(file: str, name: str | None = None):
    return model_of((EXAMPLES / file).read_text(encoding="utf-8"), name)


def residuals(model, analysis, rng: random.Random) -> list[float]:
    """Each constraint, put back into the model as `d(chk) = lhs - rhs` and lowered: its rate at
    random configurations, parameters and actions (zero when the constraint holds along every
    motion; this also checks that the constraint is DCML text)."""
    out = []
    for constraint in analysis.constraints:
        lhs, rhs = constraint.split(" = ")
        text = model.text.replace("CONFIG : ", "CONFIG : chk, ", 1).replace("END;", f"d(chk) = {lhs} - ({rhs});\nEND;")
        checked = model_of(text)
        f = system.rates(checked)[0]
        point = {s: sympy.Rational(rng.randint(-90, 90), 37) for s in f.free_symbols}
        for p in checked.params:  # positive parameters, as the models mean them
            point[sympy.Symbol(p.name, real=True)] = sympy.Rational(rng.randint(5, 90), 37)
        out.append(abs(float(f.xreplace(point).evalf(30))))
    return out


def assert_constraints_hold(model, analysis) -> None:
    assert max(residuals(model, analysis, random.Random(1)), default=0.0) < 1e-12


# -- textbook systems -------------------------------------------------------------------------------


def test_unicycle_is_nonholonomic_and_controllable_with_its_rolling_constraint():
    a = analyze_control(model_of(UNICYCLE))
    assert (a.affine, a.drift, a.fields) == (True, False, ("g_v", "g_omega"))
    assert a.ranks == (2, 3) and a.raised_by == ((1, "[g_v, g_omega]"),)
    assert (a.verdict, a.properties, a.complete) == ("controllable", ("nonholonomic", "controllable"), True)
    assert a.summary == "nonholonomic · controllable · rank 2 → 3 at depth 1"
    assert a.constraints == ("sin(theta) * d(x) - cos(theta) * d(y) = 0",)
    assert a.notes[0] == "over the configurations x, y, theta (none is algebraic)"


@pytest.mark.parametrize("file", ["listing1-differential-drive.dcml", "differential-drive.dcml"])
def test_the_papers_differential_drive(file):
    model = example(file)
    a = analyze_control(model)
    assert a.fields == ("g_u_l", "g_u_r") and a.ranks == (2, 3)
    assert a.raised_by == ((1, "[g_u_l, g_u_r]"),)
    assert a.verdict == "controllable" and "nonholonomic" in a.properties
    assert a.constraints == ("sin(theta) * d(x) - cos(theta) * d(y) = 0",)


@pytest.mark.parametrize("file", ["listing4-bart.dcml", "bart.dcml"])
def test_bart_over_its_six_differential_configurations(file):
    model = example(file)
    a = analyze_control(model)
    assert a.states == ("x_front", "y_front", "phi_front", "x_rear", "y_rear", "phi_rear")
    assert a.algebraic == ("x", "y", "theta")
    assert "x, y, theta are algebraic: functions of the differential ones" in a.notes[0]
    assert a.ranks == (4, 6) and a.verdict == "controllable"
    assert a.raised_by == ((1, "[g_left_f_s, g_right_f_s]"), (1, "[g_left_r_s, g_right_r_s]"))
    assert a.constraints == (
        "sin(phi_front) * d(x_front) - cos(phi_front) * d(y_front) + tt_steer_offset * d(phi_front) = 0",
        "sin(phi_rear) * d(x_rear) - cos(phi_rear) * d(y_rear) + tt_steer_offset * d(phi_rear) = 0",
    )
    assert_constraints_hold(model, a)


def test_bicycle_with_steering_rate_needs_a_depth_2_bracket():
    model = model_of(BICYCLE)
    a = analyze_control(model)
    assert a.ranks == (2, 3, 4)
    assert a.raised_by == ((1, "[g_v, g_steer_rate]"), (2, "[g_v, [g_v, g_steer_rate]]"))
    assert a.summary == "nonholonomic · controllable · rank 2 → 4 at depth 2"
    assert len(a.constraints) == 2
    assert_constraints_hold(model, a)


def test_car_with_trailer_rank_2_to_4_controllable():
    model = model_of(CAR_TRAILER)
    a = analyze_control(model)
    assert a.ranks == (2, 3, 4) and a.verdict == "controllable"
    assert a.raised_by == ((1, "[g_v, g_omega]"), (2, "[g_v, [g_v, g_omega]]"))
    assert len(a.constraints) == 2 and "sin(theta) * d(x) - cos(theta) * d(y) = 0" in a.constraints
    assert_constraints_hold(model, a)


@pytest.mark.parametrize(("file", "name"), [("omni.dcml", None), ("multi-model.dcml", "MecanumBase")])
def test_omnidirectional_bases_are_fully_actuated(file, name):
    a = analyze_control(example(file, name))
    assert a.ranks == (3,) and a.raised_by == () and a.constraints == ()
    assert (a.verdict, a.properties) == ("controllable", ("fully actuated", "controllable"))
    assert a.summary == "fully actuated · controllable · rank 3"


def test_phase_space_unicycle_has_drift_and_is_accessible():
    model = example("phase-space-unicycle.dcml")
    a = analyze_control(model)
    assert a.drift is True and a.fields == ("f0", "g_a", "g_alpha")
    assert a.ranks == (3, 4, 5) and a.raised_by == ((1, "[f0, g_a]"), (2, "[f0, [f0, g_a]]"))
    assert (a.verdict, a.properties) == ("accessible", ("drift", "accessible"))
    assert any("small-time local controllability is not decided" in n for n in a.notes)
    assert a.constraints == ("d(x) = v * cos(theta)", "d(y) = v * sin(theta)", "d(theta) = omega")
    assert_constraints_hold(model, a)


def test_drift_along_the_input_is_not_accessible():
    a = analyze_control(model_of(ALONG))
    assert a.ranks == (1, 1) and a.verdict == "not accessible"
    assert any("small-time local controllability is not decided" in n for n in a.notes)


@pytest.mark.parametrize(
    ("text", "reason", "action"),
    [
        (STEERED_CAR, "`d(theta)` uses `tan(phi)` and `phi` is an action", "phi"),
        (BILINEAR, "`d(y)` uses `a * b`, a product of the actions `a` and `b`", "a"),
    ],
)
def test_a_model_that_is_not_control_affine_says_where(text, reason, action):
    a = analyze_control(model_of(text))
    assert (a.affine, a.drift, a.ranks, a.constraints) == (False, None, (), ())
    assert a.not_affine == reason and a.verdict == "not control-affine"
    assert a.summary == f"not control-affine: {reason}"
    assert any(f"`d({action}) = {action}_rate`" in n for n in a.notes)


def test_the_bicycle_example_is_not_control_affine():
    reason = analyze_control(example("bicycle.dcml")).not_affine
    assert reason == "`d(theta)` uses `tan(delta)` and `delta` is an action"


def test_an_involutive_distribution_is_holonomic_with_its_submanifold():
    model = model_of(INVOLUTIVE)
    a = analyze_control(model)
    assert a.ranks == (2, 2) and a.raised_by == () and a.complete
    assert (a.verdict, a.properties) == ("holonomic", ("holonomic",))
    assert "reachable set 2-dimensional" in a.summary
    assert any("2-dimensional submanifold of the 3-dimensional" in n for n in a.notes)
    assert a.constraints == ("y * d(x) + x * d(y) - d(z) = 0",)  # d(z - x*y) = 0
    assert_constraints_hold(model, a)


def test_brackets_that_stop_short_of_n_are_nonholonomic_not_controllable():
    a = analyze_control(model_of(STUCK))
    assert a.ranks == (2, 3, 3) and a.verdict == "nonholonomic"
    assert a.properties == ("nonholonomic", "not controllable")
    assert "d(w) = 0" in a.constraints


# -- random linear driftless systems: the rank known by construction -------------------------------


def _unimodular(rng: random.Random, n: int) -> sympy.Matrix:
    """An integer matrix with determinant ±1: a random upper times a random lower unit triangle."""
    upper = sympy.Matrix(n, n, lambda i, j: 1 if i == j else rng.randint(-3, 3) if j > i else 0)
    lower = sympy.Matrix(n, n, lambda i, j: rng.choice((1, -1)) if i == j else rng.randint(-3, 3) if j < i else 0)
    return upper * lower


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(1, 4), st.integers(1, 4), st.data(), st.integers(0, 2**32))
def test_random_linear_driftless_systems_have_the_rank_they_were_built_with(n, m, data, seed):
    k = data.draw(st.integers(0, min(n, m)), label="rank")
    rng = random.Random(seed)
    shape = sympy.Matrix(n, m, lambda i, j: 1 if i == j and i < k else 0)
    b = _unimodular(rng, n) * shape * _unimodular(rng, m)
    assert b.rank() == k  # by construction
    states = [f"x{i}" for i in range(n)]
    actions = [f"u{j}" for j in range(m)]
    equations = [
        f"d({s}) = " + (" + ".join(f"({b[i, j]}) * {u}" for j, u in enumerate(actions) if b[i, j] != 0) or "0") + ";"
        for i, s in enumerate(states)
    ]
    text = f"BEGIN Linear\nACTION : {', '.join(actions)};\nCONFIG : {', '.join(states)};\n" + "\n".join(equations)
    model = model_of(text + "\nEND;\n")
    a = analyze_control(model, deadline=60)
    assert a.affine and a.drift is False and a.complete
    assert a.ranks[0] == k and set(a.ranks) == {k}  # constant fields: every bracket is zero
    assert a.verdict == ("controllable" if k == n else "holonomic")
    assert len(a.constraints) == n - k
    assert_constraints_hold(model, a)


# -- limits: the deadline and the depth -------------------------------------------------------------


def test_a_tiny_deadline_gives_a_partial_answer_that_says_so():
    a = analyze_control(model_of(CAR_TRAILER), deadline=1e-9)
    assert not a.complete and a.verdict == "unknown"
    assert a.ranks == (2,)
    assert a.stopped == "rank ≥ 2 at depth 1, stopped (deadline 1e-09 s)"
    assert a.stopped in a.summary
    assert "constraints not computed (deadline 1e-09 s)" in a.notes


def test_a_depth_limit_stops_with_what_it_found():
    a = analyze_control(model_of(CAR_TRAILER), depth=1)
    assert not a.complete and a.ranks == (2, 3) and a.raised_by == ((1, "[g_v, g_omega]"),)
    assert a.verdict == "nonholonomic" and a.stopped == "rank ≥ 3 at depth 1, stopped (depth limit 1)"
    assert a.summary == "nonholonomic · rank ≥ 3 at depth 1, stopped (depth limit 1)"


# -- the facts stage ---------------------------------------------------------------------------------


def test_the_analysis_is_the_facts_stage_analysed_computed_once_per_model_text():
    text = UNICYCLE.replace("Unicycle", "UnicycleOnce")
    first, second = model_of(text), model_of("// another document\n" + text)
    before = facts.FACTS.computed["analysed"]
    a = analyze_control(first)
    assert analyze_control(second) is a
    assert facts.FACTS.computed["analysed"] == before + 1
    assert facts.peek(first, "analysed") is a
    assert analyze_control(first, depth=5).to_json() == a.to_json()  # other options: computed afresh, same answer


def test_to_json_is_plain_data():
    import json

    data = analyze_control(model_of(UNICYCLE)).to_json()
    assert json.loads(json.dumps(data)) == data
    assert data["ranks"] == [2, 3] and data["brackets"] == [{"depth": 1, "bracket": "[g_v, g_omega]"}]


# -- linearization -----------------------------------------------------------------------------------


def test_linearize_a_driftless_system_at_rest_is_never_controllable():
    lin = linearize(model_of(UNICYCLE), {"theta": 0.5})
    assert lin.A == [[0.0] * 3] * 3
    assert [v for row in lin.B for v in row] == pytest.approx([math.cos(0.5), 0, math.sin(0.5), 0, 0, 1])
    assert lin.kalman_rank == 2
    assert "never controllable" in lin.note


def test_linearize_in_motion_and_with_defaults():
    lin = linearize(model_of(UNICYCLE), {"v": 1})
    assert lin.A == [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]]
    assert lin.kalman_rank == 3 and lin.note is None
    dd = linearize(example("differential-drive.dcml"), {"u_l": 1, "u_r": 1})
    assert dd.at["L"] == 0.16 and dd.at["r"] == 0.033  # the model's defaults
    assert dd.A[1][2] == pytest.approx(0.033) and dd.kalman_rank == 3
    phase = linearize(example("phase-space-unicycle.dcml"), {"v": 0.5}, params={"b_v": 0})
    assert phase.A[3][3] == 0.0 and phase.at["b_v"] == 0.0 and phase.kalman_rank == 5


def test_linearize_bart_over_its_differential_configurations():
    lin = linearize(example("bart.dcml"), {})
    assert lin.states == ("x_front", "y_front", "phi_front", "x_rear", "y_rear", "phi_rear")
    assert len(lin.A) == 6 and len(lin.B) == 6 and len(lin.B[0]) == 4
    assert lin.kalman_rank == 4


@pytest.mark.parametrize(
    ("file", "at", "message"),
    [
        ("listing1-differential-drive.dcml", {}, "parameter `L` of `DifferentialDrive` has no default"),
        ("unicycle.dcml", {"speed": 1}, "`speed` is not a configuration, action or parameter of `Unicycle`"),
        ("bart.dcml", {"x": 1}, "`x` is algebraic (a function of x_front, y_front"),
        # the model's limits hold at a linearization point as everywhere (language.values)
        ("bicycle.dcml", {"delta": 1.5707963267948966}, "is outside the limits [-0.6, 0.6] of the action `delta`"),
        ("bicycle.dcml", {"L": 20}, "20 is outside the limits [0.5, 10] of `L`"),
    ],
)
def test_linearize_refuses_a_wrong_point_by_name(file, at, message):
    with pytest.raises(AnalysisError) as caught:
        linearize(example(file), at)
    assert message in str(caught.value)


def test_a_huge_but_finite_rate_is_still_a_number():
    """tan(pi/2) is huge but finite in doubles (delta unlimited here, a configuration)."""
    assert linearize(model_of(BICYCLE), {"delta": 1.5707963267948966}).kalman_rank >= 0


JUNK = [None, True, math.nan, math.inf, "x", "", [], [1.0], {}, b"x", object(), complex(1, 1)]


# ids the same in every process (pytest-xdist's workers must collect the same names): no address
@pytest.mark.parametrize("value", JUNK, ids=lambda v: "object()" if type(v) is object else repr(v))
def test_linearize_refuses_a_value_that_is_not_a_finite_number(value):
    m = model_of(UNICYCLE)
    with pytest.raises(AnalysisError, match="`theta` must be a finite number"):
        linearize(m, {"theta": value})
    with pytest.raises(AnalysisError, match="must be a finite number"):
        linearize(model_of(BICYCLE), {}, params={"L": value})


@pytest.mark.parametrize(("at", "params"), [(None, None), ("theta=1", None), ([("theta", 1.0)], None), ({}, 3)])
def test_linearize_wants_names_to_values(at, params):
    with pytest.raises(AnalysisError, match="give the point and the parameters by name"):
        linearize(model_of(UNICYCLE), at, params=params)


def test_numbers_of_any_real_type_are_taken():
    import numpy as np

    lin = linearize(model_of(UNICYCLE), {"theta": np.float64(0.5), "v": np.int64(1)})
    assert lin.A[1][2] == pytest.approx(math.cos(0.5))


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"deadline": None}, "deadline=None must be a number of seconds > 0"),
        ({"deadline": 0}, "deadline=0 must be"),
        ({"deadline": math.nan}, "deadline=nan must be"),
        ({"deadline": "5"}, "deadline='5' must be"),
        ({"depth": -1}, "depth=-1 must be a whole number >= 0"),
        ({"depth": 2.0}, "depth=2.0 must be"),
        ({"depth": True}, "depth=True must be"),
    ],
)
def test_analysis_options_of_the_wrong_kind_are_refused(options, message):
    with pytest.raises(AnalysisError, match=message):
        analyze_control(model_of(UNICYCLE), **options)


def test_an_infinite_deadline_is_no_deadline():
    assert analyze_control(model_of(UNICYCLE), deadline=math.inf).verdict == "controllable"
