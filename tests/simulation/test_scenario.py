"""Scenario files: every mistake gets one message naming the file, the dotted key and the fix; a
good scenario gives every value `simulate` needs, by name (defaults filled, algebraic
configurations computed)."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import dcml
import numpy as np
import pytest
from dcml import scenario as S

from .models import simulation_scenarios

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

DRIVE = """
[model]
file = "drive.dcml"

[initial]
x = 0
y = 0
theta = 0

[actions]
u_l = 1
u_r = 2

[simulation]
t_end = 5
"""
#: A differential drive with defaults and limits, and a model without defaults with an algebraic
#: configuration (a copy next to each test's scenario, so `model.file` is relative to it).
MODELS = {
    "drive.dcml": (EXAMPLES / "differential-drive.dcml").read_text(encoding="utf-8"),
    "bart.dcml": (EXAMPLES / "bart.dcml").read_text(encoding="utf-8"),
    "line.dcml": "BEGIN Line\nACTION : v;\nPARAM : k;\nCONFIG : x, w;\nd(x) = k * v;\nw = 2 * x;\nEND;\n",
}


def write(folder: Path, text: str, name: str = "s.toml") -> Path:
    for model, source in MODELS.items():
        (folder / model).write_text(source, encoding="utf-8")
    path = folder / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def bound(folder: Path, text: str, plotting: bool = False) -> S.Setup:
    scenario = S.read(write(folder, text))
    path = S.locate_model(scenario)
    model = S.choose_model(scenario, list(dcml.load(path).models), str(path))
    return S.bind_simulation(scenario, model, plotting=plotting)


def error(folder: Path, text: str, plotting: bool = False) -> str:
    """The one-line message of the scenario's mistake (read or bind)."""
    with pytest.raises(S.ScenarioError) as caught:
        bound(folder, text, plotting)
    message = caught.value.message
    assert "\n" not in message
    assert message.startswith(str(folder / "s.toml") + ": ")
    return message


def edit(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


# -- a good scenario ------------------------------------------------------------------------------
def test_a_good_scenario_gives_every_value_by_name(tmp_path):
    setup = bound(tmp_path, DRIVE)
    assert setup.params == {"L": 0.16, "r": 0.033}  # the model's defaults
    assert setup.x0 == {"x": 0.0, "y": 0.0, "theta": 0.0}
    assert setup.t_end == 5.0 and setup.dt is None
    assert (setup.method, setup.engine, setup.rtol, setup.atol) == ("auto", "auto", 1e-8, 1e-10)
    assert (setup.plot.x, setup.plot.y, setup.plot.heading) == ("x", "y", "theta")


def test_dense_is_a_boolean_of_the_simulation_table(tmp_path):
    assert bound(tmp_path, DRIVE).dense is True  # outputs from the interpolant by default
    assert bound(tmp_path, edit(DRIVE, "t_end = 5", "t_end = 5\ndense = false")).dense is False
    message = error(tmp_path, edit(DRIVE, "t_end = 5", 't_end = 5\ndense = "no"'))
    assert ": simulation.dense: must be true or false, not the string 'no'; write e.g. dense = false" in message


def test_a_t_end_before_the_schedule_ends_simulates_its_first_entries(tmp_path):
    """A shorter run of a scenario with a schedule (t_end before some entry's `until`) is no error:
    the open last entry used to end at t_end, which then came before the entries it follows."""
    from dcml.simulation import simulate

    text = DRIVE.replace("[actions]\nu_l = 1\nu_r = 2\n", "") + textwrap.dedent(
        """
        [[actions.schedule]]
        until = 2
        u_l = 1
        u_r = 3

        [[actions.schedule]]
        until = 4
        u_l = 3
        u_r = 1

        [[actions.schedule]]
        u_l = 2
        u_r = 2
        """
    )
    for t_end in (1.5, 3.0, 10.0):
        setup = bound(tmp_path, text.replace("t_end = 5", f"t_end = {t_end}"))
        model = dcml.load(tmp_path / "drive.dcml").models[0]
        assert [s.until for s in setup.actions.segments] == [2.0, 4.0, math.inf]
        tr = simulate(model, setup.x0, setup.actions, setup.t_end, params=setup.params, outputs=0.5)
        assert tr.t[-1] == t_end
        np.testing.assert_array_equal(tr["u_l"][tr.t < 2], 1.0)  # the first entry's values while it holds


def test_given_values_win_over_defaults_and_a_schedule_takes_constants_for_every_entry(tmp_path):
    text = DRIVE.replace("[actions]\nu_l = 1\nu_r = 2\n", "") + textwrap.dedent(
        """
        [params]
        L = 0.2

        [actions]
        u_l = 1

        [[actions.schedule]]
        until = 2
        u_r = 3

        [[actions.schedule]]
        u_l = 2
        u_r = "1 + sin(t)"
        """
    )
    setup = bound(tmp_path, text)
    assert setup.params == {"L": 0.2, "r": 0.033}
    segments = setup.actions.segments
    assert [s.until for s in segments] == [2.0, math.inf]  # the last holds to the end, whatever t_end
    assert segments[0].values == (1.0, 3.0)
    assert segments[1].values[0] == 2.0 and segments[1].values[1].text == "1 + sin(t)"


def test_algebraic_configurations_are_computed_and_may_be_given_when_they_agree(tmp_path):
    text = """
    [model]
    file = "bart.dcml"
    [initial]
    x_front = 0.25
    y_front = 0
    phi_front = 0
    x_rear = -0.25
    y_rear = 0
    phi_rear = 0
    theta = -5.497787143782138  # pi/4 less a full turn: the same angle
    [actions]
    left_f_s = 1
    right_f_s = 1
    left_r_s = 1
    right_r_s = 1
    [simulation]
    t_end = 1
    """
    setup = bound(tmp_path, text)
    assert setup.algebraic["x"] == 0.0 and setup.algebraic["y"] == 0.0
    assert setup.algebraic["theta"] == pytest.approx(math.pi / 4)
    assert "theta" not in setup.x0


def test_the_methods_and_engines_are_the_engines_own():
    from dcml.simulation import methods

    assert ("auto", *methods.SIMULATE) == S.METHODS


# -- mistakes found while reading ---------------------------------------------------------------
def test_invalid_toml(tmp_path):
    message = error(tmp_path, DRIVE + "\n[simulation\n")
    assert "not valid TOML" in message and "line" in message


def test_not_utf8(tmp_path):
    path = write(tmp_path, DRIVE)
    path.write_bytes(b"# \xff\n" + path.read_bytes())
    with pytest.raises(S.ScenarioError, match=r"s\.toml: not UTF-8 text \(byte 2\); save the file as UTF-8"):
        S.read(path)


def test_unknown_table_with_a_suggestion(tmp_path):
    message = error(tmp_path, DRIVE + "\n[parms]\nL = 1\n")
    assert ": parms: unknown table; did you mean `params`? the tables are: model, params" in message


def test_a_key_outside_its_table(tmp_path):
    message = error(tmp_path, "t_end = 3\n" + DRIVE)
    assert message.endswith(": t_end: `t_end` belongs in the [simulation] table; write it under a [simulation] header")


def test_a_table_given_as_a_value(tmp_path):
    message = error(tmp_path, 'params = 3\n[model]\nfile = "drive.dcml"\n')
    assert ": params: must be a table, not the number 3; write it as a [params] header" in message


def test_unknown_key_with_a_suggestion(tmp_path):
    message = error(tmp_path, edit(DRIVE, "t_end = 5", "t_end = 5\nrtl = 1e-6"))
    assert ": simulation.rtl: unknown key in [simulation]; did you mean `rtol`? the keys are: t_end, dt" in message


def test_wrong_type_of_a_number(tmp_path):
    message = error(tmp_path, edit(DRIVE, "x = 0", 'x = "0"'))
    assert ": initial.x: must be a number, not the string '0'; write e.g. x = 0" in message


def test_a_boolean_is_not_a_number(tmp_path):
    message = error(tmp_path, edit(DRIVE, "t_end = 5", "t_end = true"))
    assert ": simulation.t_end: must be a number, not the boolean true; write e.g. t_end = 10" in message


def test_a_number_must_be_finite(tmp_path):
    message = error(tmp_path, DRIVE + "[params]\nL = inf\n")
    assert ": params.L: must be a finite number, not inf" in message


def test_model_file_of_the_wrong_type(tmp_path):
    message = error(tmp_path, edit(DRIVE, 'file = "drive.dcml"', "file = 3"))
    assert ': model.file: must be a string, not the number 3; write e.g. file = "robot.dcml"' in message


@pytest.mark.parametrize("t_end", ["0", "-2.5"])
def test_t_end_must_be_positive(tmp_path, t_end):
    message = error(tmp_path, edit(DRIVE, "t_end = 5", f"t_end = {t_end}"))
    assert f": simulation.t_end: must be greater than 0, not {float(t_end):g}; give the end time in s" in message


def test_t_end_missing(tmp_path):
    message = error(tmp_path, edit(DRIVE, "t_end = 5", ""))
    assert ": simulation.t_end: missing; give the end time in s: [simulation] t_end = 10 (or --t 10)" in message


@pytest.mark.parametrize("rtol", ["0", "1.5", "1e-20", "-1e-6"])
def test_rtol_out_of_range(tmp_path, rtol):
    message = error(tmp_path, edit(DRIVE, "t_end = 5", f"t_end = 5\nrtol = {rtol}"))
    assert ": simulation.rtol: " in message and "is out of range: a relative tolerance lies in [2.22e-14, 1)" in message


@pytest.mark.parametrize("atol", ["0", "-1e-9"])
def test_atol_out_of_range(tmp_path, atol):
    message = error(tmp_path, edit(DRIVE, "t_end = 5", f"t_end = 5\natol = {atol}"))
    assert ": simulation.atol: " in message and "out of range: an absolute tolerance is greater than 0" in message


def test_output_step_not_positive(tmp_path):
    message = error(tmp_path, edit(DRIVE, "t_end = 5", "t_end = 5\ndt = 0"))
    assert ": simulation.dt: must be greater than 0, not 0; give the output step in s: dt = 0.01" in message


def test_output_step_longer_than_the_run(tmp_path):
    message = error(tmp_path, edit(DRIVE, "t_end = 5", "t_end = 5\ndt = 6"))
    assert ": simulation.dt: the output step 6 is longer than t_end = 5" in message


def test_unknown_method_with_a_suggestion(tmp_path):
    message = error(tmp_path, edit(DRIVE, "t_end = 5", 't_end = 5\nmethod = "rk45"'))
    assert ": simulation.method: unknown value `rk45`; did you mean `RK45`? the values are: auto, RK45" in message


def test_unknown_engine(tmp_path):
    message = error(tmp_path, edit(DRIVE, "t_end = 5", 't_end = 5\nengine = "gpu"'))
    assert ": simulation.engine: unknown value `gpu`; the values are: auto, scipy, native" in message


def test_schedule_not_an_array_of_tables(tmp_path):
    message = error(tmp_path, edit(DRIVE, "u_r = 2", "u_r = 2\nschedule = 3"))
    assert ": actions.schedule: must be an array of tables, not the number 3; write each piece as an" in message


def test_schedule_times_must_increase(tmp_path):
    text = DRIVE + "[[actions.schedule]]\nuntil = 2\n[[actions.schedule]]\nuntil = 1\n"
    message = error(tmp_path, text)
    assert ": actions.schedule[1].until: 1 (the 2nd [[actions.schedule]]) does not come after 2; the times" in message


def test_schedule_until_missing_before_the_last_entry(tmp_path):
    text = DRIVE + "[[actions.schedule]]\nu_l = 1\n[[actions.schedule]]\nuntil = 5\n"
    message = error(tmp_path, text)
    assert ": actions.schedule[0].until: missing (the 1st [[actions.schedule]]); give the time" in message


def test_schedule_until_of_the_wrong_type(tmp_path):
    text = (
        DRIVE + '[[actions.schedule]]\nuntil = 1\n[[actions.schedule]]\nuntil = 2\n[[actions.schedule]]\nuntil = "4"\n'
    )
    message = error(tmp_path, text)
    assert ": actions.schedule[2].until: must be a number, not the string '4'; write e.g. until = 2.5" in message


def test_action_value_of_the_wrong_type(tmp_path):
    message = error(tmp_path, edit(DRIVE, "u_r = 2", "u_r = [2]"))
    assert (
        ': actions.u_r: must be a number or an expression string, not an array; write e.g. 0.5 or "0.5 * sin(t)"'
        in (message)
    )


def test_empty_action_expression(tmp_path):
    message = error(tmp_path, edit(DRIVE, "u_r = 2", 'u_r = " "'))
    assert ": actions.u_r: is an empty expression" in message


def test_plot_options_of_the_wrong_shape(tmp_path):
    assert ": plot.size: must be [width, height] in inches, not the number 3; write size = [10, 7]" in error(
        tmp_path, DRIVE + "[plot]\nsize = 3\n"
    )
    assert ": plot.dpi: must be between 10 and 1000, not 5; write e.g. dpi = 100" in error(
        tmp_path, DRIVE + "[plot]\ndpi = 5\n"
    )
    assert ": plot.heading: must be a string, not the number 1" in error(tmp_path, DRIVE + "[plot]\nheading = 1\n")


# -- mistakes found against the model -------------------------------------------------------------
def test_model_file_missing(tmp_path):
    message = error(tmp_path, DRIVE.replace('[model]\nfile = "drive.dcml"\n', ""))
    assert (
        ': model.file: missing; name the model file, relative to the scenario: [model] file = "robot.dcml"' in message
    )


def test_model_file_that_does_not_exist_with_a_suggestion(tmp_path):
    message = error(tmp_path, edit(DRIVE, "drive.dcml", "drvie.dcml"))
    assert f": model.file: no such file {tmp_path / 'drvie.dcml'}; did you mean `drive.dcml`?" in message


def test_unknown_model_name_with_a_suggestion(tmp_path):
    message = error(tmp_path, edit(DRIVE, 'file = "drive.dcml"', 'file = "drive.dcml"\nname = "DiferentialDrive"'))
    assert ": model.name: no model `DiferentialDrive` in" in message
    assert "; did you mean `DifferentialDrive`? its models: DifferentialDrive" in message


def test_a_file_of_several_models_needs_a_name(tmp_path):
    (tmp_path / "two.dcml").write_text(MODELS["line.dcml"] + MODELS["line.dcml"].replace("Line", "Other"))
    message = error(tmp_path, edit(DRIVE, "drive.dcml", "two.dcml"))
    assert ": model.name: missing: " in message and '(Line, Other); choose one: name = "Line"' in message


def test_unknown_parameter_with_a_suggestion(tmp_path):
    message = error(tmp_path, DRIVE + "[params]\nLL = 0.2\n")
    assert (
        ": params.LL: unknown parameter `LL` of DifferentialDrive (its parameters: L, r); did you mean `L`?" in message
    )


def test_a_name_in_the_wrong_table(tmp_path):
    message = error(tmp_path, DRIVE + "[params]\nu_l = 0.2\n")
    assert ": params.u_l: `u_l` is an action of DifferentialDrive, not a parameter; move it to [actions]" in message


def test_a_parameter_without_default_is_required(tmp_path):
    text = edit(DRIVE, "drive.dcml", "line.dcml").replace("y = 0\ntheta = 0\n", "w = 0\n")
    text = text.replace("u_l = 1\nu_r = 2", "v = 1")
    message = error(tmp_path, text)
    assert (
        ": params.k: missing: Line's parameter `k` has no default; give its value: [params] k = … (or -p k=…)"
        in message
    )


def test_a_parameter_outside_its_limits(tmp_path):
    message = error(tmp_path, DRIVE + "[params]\nL = 2\n")
    assert ": params.L: 2 is outside the limits [0.05, 1] of `L`; give a value inside them" in message


def test_unknown_configuration_with_a_suggestion(tmp_path):
    message = error(tmp_path, edit(DRIVE, "theta = 0", "theta = 0\ntheta0 = 1"))
    assert (
        ": initial.theta0: unknown configuration `theta0` of DifferentialDrive (its configurations: x, y, theta);"
        in (message)
    )
    assert "did you mean `theta`?" in message


def test_a_differential_configuration_is_required(tmp_path):
    message = error(tmp_path, edit(DRIVE, "theta = 0", ""))
    assert (
        ": initial.theta: missing: the start value of every differential configuration is needed; give it:" in message
    )


def test_an_algebraic_configuration_that_disagrees(tmp_path):
    text = edit(DRIVE, "drive.dcml", "line.dcml").replace("y = 0\ntheta = 0\n", "w = 1\n")
    text = text.replace("u_l = 1\nu_r = 2", "v = 1") + "[params]\nk = 1\n"
    message = error(tmp_path, text)
    assert (
        ": initial.w: 1 disagrees with 0, the value Line's equation for `w` gives from the other configurations;"
        in (message)
    )
    assert "leave `w` out (it is computed)" in message


def test_unknown_action_with_a_suggestion(tmp_path):
    message = error(tmp_path, edit(DRIVE, "u_r = 2", "u_r = 2\nu_rr = 1"))
    assert ": actions.u_rr: unknown action `u_rr` of DifferentialDrive (its actions: u_l, u_r); did you mean" in message


def test_unknown_action_in_a_schedule_entry(tmp_path):
    message = error(tmp_path, DRIVE + "[[actions.schedule]]\nu_x = 1\n")
    assert ": actions.schedule[0].u_x: unknown action `u_x` of DifferentialDrive" in message


def test_an_action_is_required(tmp_path):
    message = error(tmp_path, edit(DRIVE, "u_r = 2", ""))
    assert (
        ': actions.u_r: missing: every action needs a value; give it: [actions] u_r = 0 or "sin(t)" (or -u u_r=0)'
        in message
    )


def test_an_action_is_required_in_every_schedule_entry(tmp_path):
    text = edit(DRIVE, "u_r = 2", "") + "[[actions.schedule]]\nuntil = 1\nu_r = 1\n[[actions.schedule]]\nu_l = 2\n"
    message = error(tmp_path, text)
    assert ": actions.schedule[1].u_r: missing (the 2nd [[actions.schedule]]): every action needs a value" in message


def test_an_action_outside_its_limits(tmp_path):
    message = error(tmp_path, edit(DRIVE, "u_r = 2", "u_r = 7"))
    assert ": actions.u_r: 7 is outside the limits [-6.7, 6.7] of the action `u_r`" in message


def test_a_schedule_that_ends_before_t_end(tmp_path):
    message = error(tmp_path, DRIVE + "[[actions.schedule]]\nuntil = 1\n[[actions.schedule]]\nuntil = 4\n")
    assert ": actions.schedule[1].until: the schedule ends at 4 s, before t_end = 5 s; extend it, or leave" in message


def test_an_expression_that_does_not_parse(tmp_path):
    message = error(tmp_path, edit(DRIVE, "u_r = 2", 'u_r = "2 * sin(t"'))
    assert ": actions.u_r: `2 * sin(t` is not a DCML expression" in message


def test_an_expression_that_reads_an_unknown_name(tmp_path):
    message = error(tmp_path, DRIVE + '[[actions.schedule]]\nu_r = "thetta + 1"\n')
    assert ": actions.schedule[0].u_r: `thetta + 1` reads `thetta` (did you mean `theta`?)" in message


def test_a_plot_configuration_that_does_not_exist(tmp_path):
    message = error(tmp_path, DRIVE + '[plot]\nx = "xx"\n')
    assert ": plot.x: unknown configuration `xx` of DifferentialDrive (its configurations: x, y, theta);" in message


def test_a_plot_of_a_model_without_y(tmp_path):
    text = edit(DRIVE, "drive.dcml", "line.dcml").replace("y = 0\ntheta = 0\n", "")
    text = text.replace("u_l = 1\nu_r = 2", "v = 1") + "[params]\nk = 1\n"
    plot = bound(tmp_path, text, plotting=True).plot
    assert (plot.x, plot.y, plot.heading) == (None, None, None)  # no path panel: the defaults do not apply
    message = error(tmp_path, text + '[plot]\nx = "x"\n', plotting=True)
    assert ': plot.y: Line has no configuration `y`; name the one to plot against plot.x: [plot] y = "…"' in message


def test_rk4_needs_an_output_step(tmp_path):
    message = error(tmp_path, edit(DRIVE, "t_end = 5", 't_end = 5\nmethod = "RK4"'))
    assert (
        ": simulation.dt: missing: the RK4 method takes fixed steps, of the output step; give it: dt = 0.01" in message
    )


def test_every_example_robot_has_a_scenario_that_binds():
    """A simulation scenario per example model, each naming a model file next to it and checking out
    against it."""
    covered = set()
    for path in simulation_scenarios():
        scenario = S.read(path)
        model_path = S.locate_model(scenario)
        model = S.choose_model(scenario, list(dcml.load(model_path).models), str(model_path))
        S.bind_simulation(scenario, model, plotting=True)
        covered.add((model_path.name, model.name))
    models = {(p.name, m.name) for p in EXAMPLES.glob("*.dcml") for m in dcml.load(p).models}
    assert models - covered == set()
