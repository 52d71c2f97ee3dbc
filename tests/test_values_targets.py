"""Values, limits and angles in every target, compiled and run with its real toolchain (javac
against Commons Math 3, gcc in strict C99, g++ in strict C++17, the generated Python): the
defaults, the limits and the periodic flags read back from the running code, the projection's wrap
of periodic configurations (one formula, the same doubles in every target), the refusal of a
parameter that has no default and was never set, and `dcml.numeric.compile` filling the defaults.
"""

from __future__ import annotations

import math
from pathlib import Path

import dcml
import dcml.numeric
import numpy as np
import pytest
from test_codegen_harness import (
    VALUE_KEYS,
    ValuesRequest,
    assert_close,
    have_gcc,
    have_gpp,
    have_java,
    probe_c,
    probe_cpp,
    probe_java,
    probe_python,
    reference_projection,
    require,
)

ROOT = Path(__file__).resolve().parents[1]
TAU = 2 * math.pi
VALUES = """\
BEGIN Rover
PACKAGE : robotics.values;
ACTION : v in [-1, 1], w;
PARAM : L = 2.5, r = 0.05 in [0.01, 0.2], m;
CONFIG : x, theta periodic, psi periodic in [0, 2 * pi), phi in [-0.6, 0.6], c;
d(x) = v * cos(theta) * m;
d(theta) = v / L * r;
d(psi) = w;
d(phi) = w;
c = theta + 2 * phi;
END;

BEGIN Cart
PACKAGE : robotics.values;
ACTION : v;
PARAM : k = 2, b = 1 / 2;
CONFIG : x;
d(x) = k * v - b * x;
END;

BEGIN Spinner
PACKAGE : robotics.values;
ACTION : w in [-2, 2];
CONFIG : a periodic, b periodic, h;
d(a) = w;
d(b) = w;
h = 3 * a;
END;
"""

INF = math.inf
#: Projected states: 7.0 wraps into [-pi, pi) and into [0, 2*pi); so do -7.0, the upper end
#: itself (into the lower one) and values several periods away.
ROVER_STATES = (
    (0.5, 7.0, 7.0, 0.1, 0.0),
    (0.5, -7.0, -7.0, -0.1, 9.0),
    (0.0, math.pi, TAU, 0.0, 0.0),
    (0, 40.0, -40.0, 0, 0),
)
SPINNER_STATES = ((7.0, -7.0, 0.0), (-100.0, 100.0, 1.0))
REQUESTS = [
    ValuesRequest("Rover", (2.0, 0.1, 3.0), ROVER_STATES, (0.5, 0.25), (1.0, 0.5, 0.0, 0.0, 0.0)),
    ValuesRequest("Cart", (2.0, 0.5), ((1.5,),), (3.0,), (2.0,)),
    ValuesRequest("Spinner", (), SPINNER_STATES, (1.0,), (0.0, 0.0, 0.0)),
]
EXPECTED = {
    "Rover": {
        "defaults": [2.5, 0.05, math.nan],
        "u_lo": [-1.0, -INF],
        "u_hi": [1.0, INF],
        "y_lo": [-INF, -math.pi, 0.0, -0.6, -INF],
        "y_hi": [INF, math.pi, TAU, 0.6, INF],
        "periodic": [0.0, 1.0, 1.0, 0.0, 0.0],
    },
    "Cart": {"defaults": [2.0, 0.5], "u_lo": [-INF], "u_hi": [INF], "y_lo": [-INF], "y_hi": [INF], "periodic": [0.0]},
    "Spinner": {
        "defaults": [],
        "u_lo": [-2.0],
        "u_hi": [2.0],
        "y_lo": [-math.pi, -math.pi, -INF],
        "y_hi": [math.pi, math.pi, INF],
        "periodic": [1.0, 1.0, 0.0],
    },
}
UNSET = "parameter m has no default and was never set"


@pytest.fixture(scope="module")
def document():
    doc = dcml.loads(VALUES)
    assert not doc.has_errors, doc.errors
    return doc


TOOLCHAINS = {
    "python": (lambda: True, "python", probe_python),
    "c": (have_gcc, "gcc", probe_c),
    "cpp": (have_gpp, "g++ with Boost (libboost-dev)", probe_cpp),
    "java": (have_java, "javac with Commons Math 3 (libcommons-math3-java)", probe_java),
}


class _Probed(dict):
    """{target: {model: answers}}, each target built on first use (a missing toolchain skips the
    tests that need it, or fails them under DCML_REQUIRE_TOOLCHAINS=1)."""

    def __init__(self, document, out) -> None:
        super().__init__()
        self.document, self.out = document, out

    def __missing__(self, target: str) -> dict:
        have, what, probe = TOOLCHAINS[target]
        require(have(), what)
        self[target] = probe(self.document, self.out, REQUESTS)
        return self[target]


@pytest.fixture(scope="module")
def probed(document, tmp_path_factory):
    return _Probed(document, tmp_path_factory.mktemp("values"))


TARGETS = ("python", "c", "cpp", "java")


@pytest.mark.parametrize("target", TARGETS)
def test_defaults_limits_and_periodic_flags(probed, target):
    for model, expected in EXPECTED.items():
        got = probed[target][model]
        for key in VALUE_KEYS:
            np.testing.assert_array_equal(got[key], expected[key], err_msg=f"{target} {model} {key}")


@pytest.mark.parametrize("target", TARGETS)
def test_project_wraps_periodic_configurations_into_their_range(probed, target, document):
    for request in REQUESTS:
        model = document.model(request.model)
        for y, got in zip(request.states, probed[target][request.model]["project"], strict=True):
            expected = reference_projection(model, request.params, request.action, np.array(y, dtype=float))
            assert_close(got, expected, what=f"{target} {request.model} project {y}")
            for i, config in enumerate(model.configs):
                lo, hi = model.config_bounds[i]
                if config.periodic:
                    assert lo <= got[i] < hi, (target, request.model, config.name, got[i])
                    # the same angle: a whole number of periods away
                    turns = (got[i] - y[i]) / (hi - lo) if not model.is_algebraic(config.name) else 0.0
                    assert abs(turns - round(turns)) < 1e-9
                elif not model.is_algebraic(config.name):
                    assert got[i] == y[i]  # a non-periodic configuration is never clamped to its limits


def test_seven_wraps_to_the_same_double_in_every_target(probed):
    """7.0 into [-pi, pi) is 7 - 2*pi, into [0, 2*pi) also 7 - 2*pi: every target computes it with
    the same formula and gets the same values (1e-12, in fact the same doubles)."""
    rover = [probed[t]["Rover"]["project"][0] for t in TARGETS]
    assert_close(rover[0][1], 7.0 - TAU, tol=1e-15)
    assert_close(rover[0][2], 7.0 - TAU, tol=1e-15)
    assert_close(rover[0][4], 7.0 - TAU + 0.2, tol=1e-15)  # c = theta + 2*phi, read wrapped
    assert rover[0][3] == 0.1  # phi has limits but is not periodic
    for target, got in zip(TARGETS, rover, strict=True):
        assert_close(got, rover[0], tol=1e-12, what=target)
        for state in range(len(ROVER_STATES)):
            assert_close(probed[target]["Rover"]["project"][state], probed["python"]["Rover"]["project"][state])
        for state in range(len(SPINNER_STATES)):
            assert_close(probed[target]["Spinner"]["project"][state], probed["python"]["Spinner"]["project"][state])
    # the upper end of a range wraps into its lower end
    assert probed["c"]["Rover"]["project"][2][1] == -math.pi
    assert probed["c"]["Rover"]["project"][2][2] == 0.0


@pytest.mark.parametrize("target", ["python", "cpp", "java"])
def test_an_unset_parameter_without_a_default_is_refused(probed, target):
    fresh = probed[target]["Rover"]["fresh"]
    assert isinstance(fresh, str), f"{target} computed with m never set: {fresh}"
    if target == "python":
        assert fresh == "Rover() needs a value for 'm': it has no default"
    else:
        assert fresh == UNSET


@pytest.mark.parametrize("target", TARGETS)
def test_a_fresh_model_computes_with_its_defaults(probed, target):
    # Cart: d(x) = k*v - b*x with the defaults k = 2, b = 0.5, at v = 3, x = 2
    assert probed[target]["Cart"]["fresh"] == [2.0 * 3.0 - 0.5 * 2.0]
    assert probed[target]["Spinner"]["fresh"] == [1.0, 1.0, 3.0]


def test_c_callers_read_the_defaults_and_get_nan_for_a_parameter_without_one(probed):
    """C has no exceptions: f with p = M_P_DEFAULT is NaN where it reads m (documented)."""
    fresh = probed["c"]["Rover"]["fresh"]
    assert math.isnan(fresh[0]) and fresh[1] == 0.5 * 0.05 / 2.5


def test_numeric_compile_takes_the_defaults(document):
    rover = document.model("Rover")
    with pytest.raises(ValueError, match=r"needs a value for 'm' \(it has no default\)"):
        dcml.numeric.compile(rover)
    sys = dcml.numeric.compile(rover, {"m": 3.0})
    assert sys.params == (2.5, 0.05, 3.0)
    assert dcml.numeric.compile(rover, {"m": 3.0, "L": 1.0}).params == (1.0, 0.05, 3.0)
    assert dcml.numeric.compile(document.model("Cart")).params == (2.0, 0.5)
    assert sys.defaults == {"L": 2.5, "r": 0.05}
    np.testing.assert_array_equal(sys.action_bounds, [[-1, 1], [-INF, INF]])
    np.testing.assert_array_equal(sys.config_bounds[:, 0], EXPECTED["Rover"]["y_lo"])
    np.testing.assert_array_equal(sys.periodic, [False, True, True, False, False])
    projected = sys.project(np.array(ROVER_STATES[0]))
    assert_close(projected[1:3], [7.0 - TAU, 7.0 - TAU], tol=1e-15)
    batch = sys.project(np.array(ROVER_STATES, dtype=float))
    assert batch.shape == (len(ROVER_STATES), 5)
    assert np.all((batch[:, 1] >= -math.pi) & (batch[:, 1] < math.pi))
    assert np.all((batch[:, 2] >= 0) & (batch[:, 2] < TAU))


def test_python_constructor_by_name(document, tmp_path):
    from dcml import codegen

    (text,) = codegen.generate(document, "python").values()
    module: dict = {}
    exec(compile(text, "values.py", "exec"), module)
    rover = module["Rover"]
    assert rover.PARAMS == ("L", "r", "m") and rover.PARAM_DEFAULTS == {"L": 2.5, "r": 0.05}
    assert rover.CONFIGS == ("x", "theta", "psi", "phi", "c") and rover.ACTIONS == ("v", "w")
    assert rover(m=3.0)._p == (2.5, 0.05, 3.0)
    assert rover([1, 0.125, 3])._p == (1.0, 0.125, 3.0)  # the positional form stays
    assert rover(parameters=[1, 0.125, 3], action=[1, 0])._u == (1.0, 0.0)
    for outside in ({"parameters": [1, 2, 3]}, {"r": 2, "m": 3}):  # r in [0.01, 0.2], by either form
        with pytest.raises(ValueError, match=r"Rover\(\): 2 is outside the limits \[0.01, 0.2\] of `r`"):
            rover(**outside)
    with pytest.raises(TypeError, match=r"Rover\(\) has no parameter 'q'"):
        rover(m=1, q=2)
    with pytest.raises(TypeError, match="as a sequence or by name, not both"):
        rover([1, 0.125, 3], m=1)
    cart = module["Cart"]
    assert cart()._p == (2.0, 0.5)
    assert module["Spinner"]()._p == ()


LISTINGS = [ROOT / "examples" / "listing1-differential-drive.dcml", ROOT / "examples" / "listing4-bart.dcml"]


def _with_values(text: str, periodic: bool) -> str:
    """A listing with a default and limits on every parameter and action (and, with `periodic`,
    its first configuration marked periodic)."""
    out = []
    for line in text.splitlines():
        section, _, names = line.partition(" : ")
        names = names.rstrip(";")
        if section == "PARAM":
            line = f"PARAM : {', '.join(f'{n} = 1 in [0.5, 2]' for n in names.split(', '))};"
        elif section == "ACTION":
            line = f"ACTION : {', '.join(f'{n} in [-3, 3]' for n in names.split(', '))};"
        elif section == "CONFIG" and periodic:
            first, *rest = names.split(", ")
            line = f"CONFIG : {', '.join([f'{first} periodic', *rest])};"
        out.append(line)
    return "\n".join(out) + "\n"


def _kernel_code(text: str) -> dict:
    from dcml.codegen import backend
    from dcml.codegen.emitter import build_units

    document = dcml.loads(text)
    assert not document.has_errors, document.errors
    found = {}
    for target in TARGETS:
        (unit,) = build_units(list(document.models), backend(target))
        for kernel in ("rhs", "jac_x", "jac_u", "project"):
            found[target, kernel] = unit.code(kernel, unit.access())
    return found


@pytest.mark.parametrize("path", LISTINGS, ids=lambda p: p.stem)
def test_values_are_data_and_periodic_changes_only_the_projection(path):
    """The paper's listings mean the same: defaults and limits never enter f, its Jacobians or the
    projection (every target prints the same kernels), and `periodic` changes the projection only."""
    text = path.read_text()
    plain, valued, angled = (_kernel_code(t) for t in (text, _with_values(text, False), _with_values(text, True)))
    assert valued == plain
    for key, code in angled.items():
        if key[1] == "project":
            printed = " ".join(code.outputs + tuple(t for _, t in code.temporaries))
            assert code != plain[key] and ("fmod(" in printed or " % " in printed), key
        else:
            assert code == plain[key], key
