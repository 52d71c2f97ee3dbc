"""Parameter values, limits and angles: the syntax, the IR (`Decl.default`, `.bounds`, `.periodic`,
`Model.param_defaults` …), the position index over their expressions, and the checker's codes
DCML701–708."""

from __future__ import annotations

import math

import pytest
from dcml.language import Role, analyze
from dcml.language.syntax import Bounds, Number
from dcml_test_helpers import codes, find, position, seed_paths

ROBOT = """BEGIN Robot
ACTION : v in [-1, 1], w;
PARAM : L = 2.5, r = g / 100 in [0.01, 0.2], m;
CONST : g = 9.81;
CONFIG : x, theta periodic, psi periodic in [0, 2 * pi), phi in [-0.6, 0.6];
d(x) = v * L * r * m * cos(theta);
d(theta) = w;
d(psi) = w * sin(psi);
d(phi) = w + x;
END;
"""


def robot():
    doc = analyze(ROBOT)
    assert not doc.errors, doc.errors
    return doc.models[0]


# -- the IR ---------------------------------------------------------------------------------------


def test_defaults_are_kept_as_expressions_and_folded() -> None:
    m = robot()
    L, r, mass = m.params
    assert isinstance(L.default, Number) and L.default.text == "2.5" and L.default_value == 2.5
    assert r.default_value == pytest.approx(0.0981)  # folded through the constant g
    assert mass.default is None and mass.default_value is None
    assert m.param_defaults == (2.5, pytest.approx(0.0981), None)


def test_bounds_carry_expressions_values_and_the_span_from_in_to_the_bracket() -> None:
    m = robot()
    v = m.symbols["v"]
    assert isinstance(v.bounds, Bounds)
    assert (v.bounds.lower_value, v.bounds.upper_value, v.bounds.upper_open) == (-1.0, 1.0, False)
    span = m.absolute(v.bounds.span)
    assert ROBOT[span.offset : span.end_offset] == "in [-1, 1]"
    psi = m.symbols["psi"]
    assert psi.bounds.upper_open and psi.bounds.upper_value == pytest.approx(2 * math.pi)
    span = m.absolute(psi.bounds.span)
    assert ROBOT[span.offset : span.end_offset] == "in [0, 2 * pi)"


def test_periodic_flags_spans_and_ranges() -> None:
    m = robot()
    theta = m.symbols["theta"]
    assert theta.periodic and not m.symbols["x"].periodic
    span = m.absolute(theta.periodic_span)
    assert ROBOT[span.offset : span.end_offset] == "periodic"
    assert theta.range == (-math.pi, math.pi)  # a periodic configuration without limits
    assert m.symbols["x"].range is None
    assert [c.name for c in m.periodic_configs] == ["theta", "psi"]
    assert m.config_bounds == (
        (-math.inf, math.inf),
        (-math.pi, math.pi),
        (0.0, pytest.approx(2 * math.pi)),
        (-0.6, 0.6),
    )
    assert m.action_bounds == ((-1.0, 1.0), (-math.inf, math.inf))


def test_names_in_defaults_and_limits_are_uses_in_the_position_index() -> None:
    m = robot()
    g_use = find(ROBOT, "g / 100")
    hit = m.occurrence_at(g_use)
    assert hit is not None and (hit.name, hit.role, hit.equation) == ("g", Role.USE, None)
    assert [o.role for o in m.occurrences_of("g")] == [Role.USE, Role.DECLARATION]
    pi_use = find(ROBOT, "pi)")
    assert m.occurrence_at(pi_use).role is Role.CONSTANT
    assert "DCML503" not in codes(analyze(ROBOT).diagnostics)  # g is used by r's default


def test_in_and_periodic_are_still_names() -> None:
    text = (
        "BEGIN M\nACTION : in in [0, 1];\nPARAM : periodic periodic = 1;\nCONFIG : x;\nVAR : k;\n"
        "k = in * periodic;\nd(x) = k;\nEND;\n"
    )
    doc = analyze(text)
    # `periodic periodic = 1` puts the default after `periodic` (a syntax error, as the order says), and
    # the salvaged `periodic periodic` marks a parameter periodic
    assert codes(doc.errors) == ["DCML704", "DCML101"]
    text = "BEGIN M\nACTION : in in [0, 1];\nPARAM : periodic = 1;\nCONFIG : x;\nd(x) = in * periodic;\nEND;\n"
    doc = analyze(text)
    assert not doc.errors, doc.errors
    m = doc.models[0]
    assert m.symbols["in"].bounds.upper_value == 1.0 and m.symbols["periodic"].default_value == 1.0


def test_a_default_may_read_a_constant_named_in() -> None:
    text = "BEGIN M\nACTION : u;\nPARAM : k = in in [0, in];\nCONST : in = 2;\nCONFIG : x;\nd(x) = k * u;\nEND;\n"
    doc = analyze(text)
    assert not doc.errors, doc.errors
    k = doc.models[0].symbols["k"]
    assert (k.default_value, k.range) == (2.0, (0.0, 2.0))


def test_the_paper_listings_have_no_values_limits_or_angles() -> None:
    for path in seed_paths():
        m = analyze(path.read_text(encoding="utf-8")).models[0]
        assert all(d.default is None and d.bounds is None and not d.periodic for d in m.declarations)
        assert all(v is None for v in m.param_defaults)
        assert all(b == (-math.inf, math.inf) for b in m.config_bounds + m.action_bounds)


def test_missing_comma_is_still_repaired() -> None:
    text = "BEGIN M\nACTION : v w;\nCONFIG : x;\nd(x) = v + w;\nEND;\n"
    doc = analyze(text)
    assert [(d.code, d.span.line, d.span.column, d.message) for d in doc.errors] == [
        ("DCML101", *position(text, find(text, "w;")), "missing `,` between `v` and `w` in the ACTION list")
    ]
    assert [a.name for a in doc.models[0].actions] == ["v", "w"]


# -- the checker's codes ---------------------------------------------------------------------------

CODE_CASES = [
    (
        "ACTION : u in [1, -1];",
        ("DCML701", 1, 11, "in [1, -1]"),
        "the lower limit of `u` (1) is not below its upper limit (-1): write the smaller one first",
    ),
    (
        "ACTION : u;\nPARAM : k = 2 * pi in [0, 1];",
        ("DCML702", 2, 12, "2 * pi"),
        "the default of `k` (6.28319) is outside its limits [0, 1]: change the default or the limits",
    ),
    (
        "ACTION : u in [0, x];",
        ("DCML703", 1, 18, "x"),
        "the upper limit of `u` reads `x`, a configuration variable: defaults and limits are constant expressions "
        "(numbers, CONST names, `pi`, `e`, built-in functions); write a number, or declare `x` in CONST",
    ),
    (
        "ACTION : u;\nPARAM : k periodic;",
        ("DCML704", 2, 10, "periodic"),
        "`k` is a parameter: only configuration variables can be `periodic` (an angle that wraps); remove `periodic`",
    ),
    (
        "ACTION : u = 1;",
        ("DCML705", 1, 13, "1"),
        "`u` is an action: only parameters take a default value (an action's value is an input, given at every "
        "instant); remove `= …`",
    ),
    (
        "ACTION : u;\nCONST : g = 9.81 in [9, 10];",
        ("DCML706", 2, 17, "in [9, 10]"),
        "`g` is a constant: limits are for actions, parameters and configurations (a constant has one value); "
        "remove `in […]`",
    ),
    (
        "ACTION : u in [0, 1);",
        ("DCML708", 1, 19, ")"),
        "`[lower, upper)` leaves the upper limit out, which only the range of a periodic configuration does: close "
        "the limits of `u` with `]`",
    ),
]


@pytest.mark.parametrize(("sections", "where_", "message"), CODE_CASES, ids=[c[1][0] for c in CODE_CASES])
def test_each_code_at_the_offending_part(sections: str, where_: tuple, message: str) -> None:
    text = f"BEGIN M\n{sections}\nCONFIG : x;\nd(x) = u * x;\nEND;\n"
    found = [d for d in analyze(text).diagnostics if d.code.startswith("DCML7")]
    assert len(found) == 1, found
    (d,) = found
    code, line, column, part = where_
    assert (d.code, d.span.line, d.span.column) == (code, line, column)
    assert text[d.span.offset : d.span.end_offset] == part
    assert d.message == message


def angle_hints(equations: str, configs: str = "x, t", extra: str = "") -> list[str]:
    text = f"BEGIN M\nACTION : u in [-1, 1];\n{extra}CONFIG : {configs};\n{equations}\nEND;\n"
    doc = analyze(text)
    assert not doc.errors, doc.errors
    return [d.data["name"] for d in doc.diagnostics if d.code == "DCML707"]


def test_angle_hint_is_info_on_the_name_with_the_fix() -> None:
    text = "BEGIN M\nACTION : u in [-1, 1];\nCONFIG : x, t;\nd(x) = u * cos(t);\nd(t) = u;\nEND;\n"
    (d,) = [d for d in analyze(text).diagnostics if d.code == "DCML707"]
    assert (d.severity.value, d.span.line, d.span.column, d.data) == ("info", 2, 12, {"name": "t"})
    assert d.message == (
        "configuration `t` looks like an angle (the equations read it only through sin, cos and tan): mark it "
        "`t periodic` so that its value wraps into [-pi, pi)"
    )


@pytest.mark.parametrize(
    ("equations", "hinted"),
    [
        ("d(x) = u * cos(t);\nd(t) = u;", ["t"]),
        ("d(x) = sin(t - x) + cos(2 * t);\nd(t) = u;", ["x", "t"]),  # sums and integer multiples
        ("d(x) = u * cos(t * 0.5);\nd(t) = u;", []),  # not 2*pi-periodic in t
        ("d(x) = u * cos(t) + t;\nd(t) = u;", []),  # read as a value too
        ("d(x) = u * cos(t) * d(t);\nd(t) = u;", ["t"]),  # d(t) is its rate, not its value
        ("d(x) = u;\nt = atan2(x, 1) + pi / 4;", ["t"]),  # an algebraic angle
        ("d(x) = u * t;\nt = atan2(x, 1);", []),
        ("d(x) = u;\nd(t) = u;", []),  # never read
    ],
)
def test_angle_hint_detection(equations: str, hinted: list[str]) -> None:
    assert angle_hints(equations) == hinted


def test_no_angle_hint_on_a_periodic_name_nor_in_a_model_without_values() -> None:
    assert angle_hints("d(x) = u * cos(t);\nd(t) = u;", configs="x, t periodic") == []
    # a model that describes no values, limits or angles (like the paper's listings) keeps its diagnostics
    text = "BEGIN M\nACTION : u;\nCONFIG : x, t;\nd(x) = u * cos(t);\nd(t) = u;\nEND;\n"
    assert analyze(text).diagnostics == ()


def test_a_half_open_limit_on_a_configuration_suggests_periodic_only_for_a_full_turn() -> None:
    text = "BEGIN M\nACTION : u;\nCONFIG : phi in [-0.6, 0.6);\nd(phi) = u;\nEND;\n"
    (d,) = analyze(text).diagnostics
    assert d.code == "DCML708" and d.message.endswith(
        "close the limits of `phi` with `]`, or, for an angle that wraps by a full turn, mark `phi periodic`"
    )


def test_no_angle_hint_on_a_configuration_with_limits() -> None:
    """`phi in [-0.6, 0.6]` read through tan is a bounded steering angle: marking it periodic would
    wrap full left steering into nearly full right."""
    assert angle_hints("d(x) = u * tan(t);\nd(t) = u;", configs="x, t in [-0.6, 0.6]") == []
    assert angle_hints("d(x) = u * cos(t);\nd(t) = u;", configs="x, t in [-pi, pi]") == []


def period_warnings(configs: str) -> list[str]:
    text = (
        f"BEGIN M\nACTION : u in [-1, 1];\nCONST : lim = 0.6;\nCONFIG : {configs};\n"
        "d(x) = u * tan(t);\nd(t) = u;\nEND;\n"
    )
    return [d.message for d in analyze(text).diagnostics if d.code == "DCML709"]


def test_a_periodic_range_short_of_a_full_turn_is_a_warning_that_states_the_wrap() -> None:
    text = (
        "BEGIN M\nACTION : u in [-1, 1];\nCONFIG : x, phi periodic in [-0.6, 0.6);\n"
        "d(x) = u * tan(phi);\nd(phi) = u;\nEND;\n"
    )
    (d,) = analyze(text).diagnostics
    assert (d.code, d.severity.value, d.span.line, d.span.column, d.data) == (
        "DCML709",
        "warning",
        2,
        16,
        {"name": "phi"},
    )
    assert text[d.span.offset : d.span.end_offset] == "periodic"
    assert d.message == (
        "`phi` wraps with period 1.2, not a full turn (2*pi): a value of 0.7 becomes -0.5; for a limit write "
        "`phi in [-0.6, 0.6]` without `periodic`"
    )
    # the limits as written, constants and all
    (message,) = period_warnings("x, t periodic in [-lim, lim)")
    assert "write `t in [-lim, lim]` without `periodic`" in message


@pytest.mark.parametrize(
    "configs",
    [
        "x, t periodic",
        "x, t periodic in [-pi, pi)",
        "x, t periodic in [0, 2 * pi)",
        "x, t periodic in [-3.14159, 3.14159)",
    ],
)
def test_a_full_turn_is_no_warning(configs: str) -> None:
    assert period_warnings(configs) == []


# -- dcml info ------------------------------------------------------------------------------------


def test_info_shows_values_and_json_has_the_documented_schema(tmp_path) -> None:
    import json
    import subprocess
    import sys

    path = tmp_path / "robot.dcml"
    path.write_text(ROBOT, encoding="utf-8")
    dcml = [sys.executable, "-m", "dcml.cli.main", "info", str(path)]
    text = subprocess.run(dcml, capture_output=True, text=True, check=True).stdout
    assert "  y[1] = theta periodic in [-3.14159, 3.14159): differential" in text
    assert "  y[2] = psi periodic in [0, 6.28319): differential" in text
    assert "  actions: v[0] in [-1, 1], w[1]" in text
    assert "  parameters: L[0] = 2.5, r[1] = 0.0981 in [0.01, 0.2], m[2]" in text
    data = json.loads(subprocess.run([*dcml, "--format", "json"], capture_output=True, text=True, check=True).stdout)
    (m,) = data["models"]
    assert m["configs"][0] == {
        "name": "x",
        "index": 0,
        "kind": "differential",
        "bounds": [None, None],
        "periodic": False,
    }
    assert m["configs"][3]["bounds"] == [-0.6, 0.6] and m["configs"][1]["periodic"] is True
    assert m["actions"] == [
        {"name": "v", "index": 0, "bounds": [-1.0, 1.0]},
        {"name": "w", "index": 1, "bounds": [None, None]},
    ]
    assert m["params"][0] == {"name": "L", "index": 0, "default": 2.5, "bounds": [None, None]}
    assert m["params"][2]["default"] is None


# -- the formatter --------------------------------------------------------------------------------

MESSY = """BEGIN M
ACTION:v in[ -1 ,1 ],w   in [-0.5,+0.5];
PARAM : L=2.5,r = g/100 in[0.01,0.2] // wheel
        , m;
CONST : g = 9.81;
CONFIG : x,theta  periodic,psi periodic in[0,2*pi);
d(x) = v*L*r*m*cos(theta+psi);
d(theta) = w;
d(psi) = w;
END;
"""

CANONICAL = """BEGIN M
ACTION : v in [-1, 1], w in [-0.5, +0.5];
PARAM : L = 2.5, r = g / 100 in [0.01, 0.2]  // wheel
        , m;
CONST : g = 9.81;
CONFIG : x, theta periodic, psi periodic in [0, 2 * pi);
d(x) = v * L * r * m * cos(theta + psi);
d(theta) = w;
d(psi) = w;
END;
"""


def test_formatter_canonical_layout_keeps_comments_and_is_idempotent() -> None:
    from dcml.language.formatter import format_text

    assert format_text(MESSY) == CANONICAL
    assert format_text(CANONICAL) == CANONICAL
    before, after = analyze(MESSY).models[0], analyze(CANONICAL).models[0]
    assert after.param_defaults == before.param_defaults and after.config_bounds == before.config_bounds
