"""The `[uncertainty]` table: read with its defaults, documented keys, and every mistake one line
naming the file, the dotted key and a fix (reading and binding to the model)."""

from __future__ import annotations

import pytest
from dcml import scenario as scenarios
from dcml.control.uncertainty import UncertaintyRequest
from dcml.scenario.uncertainty_table import bind

from .straight_line import MODEL_FILE, ROOT, model

HEAD = f'[model]\nfile = "{MODEL_FILE.as_posix()}"\n[initial]\nx = 0\ny = 0\ntheta = 0.5\n'


def read(tmp_path, text: str):
    path = tmp_path / "s.toml"
    path.write_text(HEAD + text, encoding="utf-8")
    return scenarios.read(path)


def test_the_table_is_read_with_its_defaults_and_bound(tmp_path):
    assert read(tmp_path, "").tables.get("uncertainty") is None
    s = read(
        tmp_path,
        "[uncertainty]\n[uncertainty.params]\nr = { normal = 0.03, relative = true }\n"
        "[uncertainty.initial]\ntheta = { uniform = [0.4, 0.6] }\n[uncertainty.noise]\nu_r = 0.1\n",
    )
    request = s.tables["uncertainty"]
    assert (request.runs, request.seed, request.delay) == (UncertaintyRequest().runs, 0, 0) == (100, 0, 0)
    u = bind(s, model())
    assert u.nominal_params == (0.16, 0.033) and u.noise == (0.0, 0.1)
    (r,) = u.params
    assert (r.index, r.nominal, r.low, r.high) == (1, 0.033, 0.01, 0.3)
    assert abs(r.spread.std(r.nominal) - 0.00099) < 1e-15
    (theta,) = u.initial
    assert theta.index == 2 and theta.nominal == 0.5 and abs(theta.period - 6.283185307179586) < 1e-15
    assert bind(read(tmp_path, ""), model()).none  # no table: nothing uncertain


UNC = "[uncertainty]\n"
CASES = [
    ("runs = 0", "uncertainty.runs", "must be between 1 and 1000000, not 0"),
    ("runs = 2.5", "uncertainty.runs", "must be an integer"),
    ("seed = -1", "uncertainty.seed", "must be between 0 and"),
    ('delay = "2"', "uncertainty.delay", "must be an integer, not the string '2'"),
    ("sigma = 1", "uncertainty.sigma", "unknown key in [uncertainty]"),
    ("params = 3", "uncertainty.params", "must be a table"),
    ("[uncertainty.params]\nr = 0.03", "uncertainty.params.r", "must be a distribution, not a single number"),
    ("[uncertainty.params]\nr = { normal = 0.1, uniform = [1, 2] }", "uncertainty.params.r", "exactly one"),
    ("[uncertainty.params]\nr = { relative = true }", "uncertainty.params.r", "exactly one distribution"),
    ("[uncertainty.params]\nr = { normal = -0.1 }", "uncertainty.params.r.normal", "a standard deviation lies in"),
    ("[uncertainty.params]\nr = { normal = true }", "uncertainty.params.r.normal", "must be a number"),
    ("[uncertainty.params]\nr = { uniform = [1.03, 0.97] }", "uncertainty.params.r.uniform", "is not below the high"),
    ("[uncertainty.params]\nr = { uniform = [1] }", "uncertainty.params.r.uniform", "must be [low, high]"),
    ("[uncertainty.params]\nr = { uniform = [1, nan] }", "uncertainty.params.r.uniform[1]", "finite number"),
    ('[uncertainty.params]\nr = { normal = 0.1, relative = "yes" }', "uncertainty.params.r.relative", "true or false"),
    ("[uncertainty.params]\nr = { normal = 0.1, mean = 2 }", "uncertainty.params.r.mean", "unknown key"),
    ("[uncertainty.initial]\ntheta = [0.1]", "uncertainty.initial.theta", "must be a distribution"),
    ("[uncertainty.noise]\nu_l = -1", "uncertainty.noise.u_l", "a standard deviation lies in"),
    ("[uncertainty.noise]\nu_l = { normal = 1 }", "uncertainty.noise.u_l", "must be a number, not a table"),
    # against the model
    ("[uncertainty.params]\nrr = { normal = 0.1 }", "uncertainty.params.rr", "unknown parameter `rr`"),
    ("[uncertainty.initial]\nthetaa = { normal = 0.1 }", "uncertainty.initial.thetaa", "unknown configuration"),
    ("[uncertainty.noise]\nv = 0.1", "uncertainty.noise.v", "unknown action `v`"),
    ("[uncertainty.params]\nr = { uniform = [0.5, 0.6] }", "uncertainty.params.r", "0.00% of the time"),
    ("[uncertainty.params]\nr = { normal = 100 }", "uncertainty.params.r", "fall inside the limits [0.01, 0.3]"),
    ("[uncertainty.initial]\nx = { normal = 0.1, relative = true }", "uncertainty.initial.x.relative", "value 0"),
]


@pytest.mark.parametrize(("text", "key", "part"), CASES, ids=[f"{c[1]}:{c[2][:20]}" for c in CASES])
def test_each_mistake_names_the_file_the_key_and_a_fix(tmp_path, text, key, part):
    with pytest.raises(scenarios.ScenarioError) as caught:
        bind(read(tmp_path, UNC + text + "\n"), model())
    error = caught.value
    assert error.where.endswith("s.toml") and error.key == key, error.message
    assert part in error.message, error.message
    assert error.fix and "\n" not in error.message, error.message


def test_an_algebraic_configuration_has_no_spread_of_its_own(tmp_path):
    text = (ROOT / "examples" / "bart-plan.toml").read_text(encoding="utf-8")
    text = text.replace('file = "bart.dcml"', f'file = "{(ROOT / "examples" / "bart.dcml").as_posix()}"')
    path = tmp_path / "bart.toml"
    path.write_text(text + "\n[uncertainty.initial]\ntheta = { normal = 0.02 }\n", encoding="utf-8")
    s = scenarios.read(path)
    import dcml

    bart = dcml.load(ROOT / "examples" / "bart.dcml").model("Bart")
    with pytest.raises(scenarios.ScenarioError, match=r"uncertainty.initial.theta: `theta` is computed from the"):
        bind(s, bart)


def test_the_documented_example_binds_against_the_differential_drive(tmp_path):
    """docs/scenarios.md's [uncertainty] example, as written, and its messages are the readers'."""
    text = (ROOT / "docs" / "scenarios.md").read_text(encoding="utf-8")
    section = text[text.index("## Robustness: the `[uncertainty]` table") :]
    start = section.index("```toml\n") + len("```toml\n")
    u = bind(read(tmp_path, section[start : section.index("```\n", start)]), model())
    assert (u.runs, u.seed, u.delay, u.noise) == (1000, 1, 2, (0.1, 0.1))
    assert [b.spread.kind for b in u.params] == ["normal", "uniform"] and u.initial[0].spread.values == (0.02,)
    messages = section[section.index("```text\n") : section.index("```\n", section.index("```text\n"))]
    for case in ("r = 0.03", "r = { uniform = [0.5, 0.6] }"):
        with pytest.raises(scenarios.ScenarioError) as caught:
            bind(read(tmp_path, f"[uncertainty.params]\n{case}\n"), model())
        assert caught.value.message.replace(str(tmp_path / "s.toml"), "s.toml") in messages
