"""A model's values bound once, by the core's rule (`dcml.language.values`): a parameter outside its
limits is refused by every entry point, with the same words in each one's frame (a scenario key, a
command-line option, a Python error), and a periodic start wraps (any value) where a limited one is
refused."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import dcml
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
DRIVE = EXAMPLES / "differential-drive.dcml"
#: The core's words for L = 5 in differential-drive.dcml (`L = 0.16 in [0.05, 1]`).
REFUSED = "5 is outside the limits [0.05, 1] of `L`"

PLAN = f"""
[model]
file = "{DRIVE.as_posix()}"

[params]
L = 5

[initial]
x = 0.2
y = 0.2
theta = 0

[plan]
[plan.goal]
x = 2.7
y = 1.7

[plan.bounds]
x = [0, 3]
y = [0, 2]
"""


@pytest.fixture(scope="module")
def drive():
    document = dcml.load(DRIVE)
    assert not document.has_errors
    return document.models[0]


def _cli(*args: str) -> tuple[int, str]:
    done = subprocess.run([sys.executable, "-m", "dcml.cli.main", *args], capture_output=True, text=True, timeout=300)
    return done.returncode, done.stdout + done.stderr


def numeric_compile(model, tmp_path):
    import dcml.numeric

    with pytest.raises(ValueError) as caught:
        dcml.numeric.compile(model, {"L": 5})
    return str(caught.value)


def simulate(model, tmp_path):
    from dcml.simulation import SimulationError
    from dcml.simulation import simulate as run

    with pytest.raises(SimulationError) as caught:
        run(model, {"x": 0, "y": 0, "theta": 0}, {"u_l": 1, "u_r": 1}, 1.0, params={"L": 5})
    return str(caught.value)


def propagate(model, tmp_path):
    import numpy as np
    from dcml.simulation import SimulationError
    from dcml.simulation.batch import propagate as run

    with pytest.raises(SimulationError) as caught:
        run(model, np.zeros((2, 3)), np.ones((2, 2)), 0.01, 3, params={"L": 5}, engine="numpy")
    return str(caught.value)


def simulate_option(model, tmp_path):
    code, out = _cli("simulate", "--scenario", str(EXAMPLES / "differential-drive-circle.toml"), "-p", "L=5")
    assert code == 1, out
    return out


def scenario_key(model, tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(PLAN.replace("[plan]", "[actions]\nu_l = 1\nu_r = 1\n\n[simulation]\nt_end = 1\n\n[plan]"))
    code, out = _cli("simulate", "--scenario", str(path))
    assert code == 1, out
    return out


def planner(model, tmp_path):
    path = tmp_path / "p.toml"
    path.write_text(PLAN)
    code, out = _cli("plan", "--scenario", str(path))
    assert code == 1, out
    return out


def analyze_option(model, tmp_path):
    code, out = _cli("analyze", str(DRIVE), "--at", "L=5")
    assert code == 2, out
    return out


def linearize(model, tmp_path):
    from dcml.analysis import AnalysisError
    from dcml.analysis import linearize as run

    with pytest.raises(AnalysisError) as caught:
        run(model, {}, params={"L": 5})
    return str(caught.value)


def _generated(target: str, tmp_path: Path):
    from dcml import codegen
    from test_codegen_harness import python_module

    folder = tmp_path / target
    codegen.write(codegen.generate(dcml.load(DRIVE), target, source=DRIVE.name), folder)
    (path,) = folder.glob("*.py")
    return python_module(path, f"dcml_binding_{target}").DifferentialDrive


def generated_class(model, tmp_path):
    cls = _generated("python", tmp_path)
    with pytest.raises(ValueError) as by_name:
        cls(L=5)
    with pytest.raises(ValueError) as in_order:
        cls([5, 0.033])
    assert str(by_name.value) == str(in_order.value)
    return str(by_name.value)


def casadi_class(model, tmp_path):
    pytest.importorskip("casadi", reason="the mpc extra (casadi) is not installed")
    with pytest.raises(ValueError) as caught:
        _generated("casadi", tmp_path)().parameters(L=5)
    return str(caught.value)


@pytest.mark.parametrize(
    ("entry", "frame"),
    [
        (numeric_compile, "params: "),
        (simulate, "params: "),
        (propagate, "params: "),
        (simulate_option, "-p L=5: "),
        (scenario_key, "params.L: "),
        (planner, "params.L: "),
        (analyze_option, "--at L=5: "),
        (linearize, ""),
        (generated_class, "DifferentialDrive(): "),
        (casadi_class, "DifferentialDrive(): "),
    ],
    ids=lambda v: getattr(v, "__name__", None),
)
def test_a_parameter_outside_its_limits_is_refused_by_every_entry_point(drive, tmp_path, entry, frame):
    message = entry(drive, tmp_path)
    assert f"{frame}{REFUSED}; give a value inside them (or change the limits in the model)" in message
    assert "Traceback" not in message


def test_the_binder_fills_defaults_and_takes_names_or_param_order(drive):
    from dcml.language import values

    assert values.parameters(drive) == {"L": 0.16, "r": 0.033}
    assert values.parameters(drive, {"r": 0.05}) == {"L": 0.16, "r": 0.05}
    assert values.parameters(drive, [0.2, 0.05]) == {"L": 0.2, "r": 0.05}
    with pytest.raises(values.ValuesError) as caught:
        values.parameters(drive, [0.2])
    assert caught.value.reason == "count"


def test_the_binder_names_a_misspelt_name_and_one_of_another_kind(drive):
    from dcml.language import values

    with pytest.raises(values.ValuesError) as caught:
        values.parameters(drive, {"l": 0.2})
    assert (caught.value.name, caught.value.problem, caught.value.fix) == (
        "l",
        "unknown parameter `l` of DifferentialDrive (its parameters: L, r)",
        "did you mean `L`?",
    )
    with pytest.raises(values.ValuesError) as caught:
        values.parameters(drive, {"u_l": 0.2})
    assert caught.value.problem == "`u_l` is an action of DifferentialDrive, not a parameter"
    assert caught.value.actually == "action"


def test_a_periodic_start_wraps_and_a_limited_one_is_refused():
    from dcml.language import values

    model = dcml.loads(
        "BEGIN Steer\nACTION : w;\nCONFIG : theta periodic, phi in [-0.6, 0.6];\nd(theta) = w;\nd(phi) = w;\nEND;\n"
    ).models[0]
    values.check_start(model, {"theta": 40.0, "phi": 0.5})  # theta wraps into [-pi, pi)
    with pytest.raises(values.ValuesError) as caught:
        values.check_start(model, {"theta": 0.0, "phi": 0.7})
    assert caught.value.problem == "0.7 is outside the limits [-0.6, 0.6] of `phi`"


def test_a_given_algebraic_start_agrees_up_to_whole_periods_of_its_range():
    """`s periodic in [0, 1)`: 0.25 and 1.25 agree, 0.25 + 2*pi does not; nothing agrees with a
    value the equation cannot compute."""
    import math

    from dcml.language import values

    model = dcml.loads("BEGIN Spin\nACTION : w;\nCONFIG : a, s periodic in [0, 1);\nd(a) = w;\ns = a / 4;\nEND;\n")
    spin = model.models[0]
    values.check_agreement(spin, "s", 1.25, 0.25)
    values.check_agreement(spin, "s", 0.25 + 1e-10, 0.25)
    for computed in (0.25 - 2 * math.pi, math.nan, math.inf):
        with pytest.raises(values.ValuesError) as caught:
            values.check_agreement(spin, "s", 0.25, computed)
        assert caught.value.reason == "disagrees" and caught.value.name == "s"


def test_simulate_says_what_a_misplaced_start_value_is(drive):
    """x0 names an action: `simulate` says so in the core binder's words, as a scenario does."""
    from dcml.simulation import SimulationError
    from dcml.simulation import simulate as run

    with pytest.raises(SimulationError) as caught:
        run(drive, {"x": 0, "y": 0, "u_l": 0}, {"u_l": 1, "u_r": 1}, 1.0)
    assert str(caught.value) == "x0: `u_l` is an action of DifferentialDrive, not a configuration; give it in actions"
