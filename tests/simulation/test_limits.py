"""Limits in simulation: a start or a constant action outside its limits is refused, printed exactly;
a configuration (differential or algebraic) or an expression action that leaves its limits during
the run stops it at the crossing (on_limit "stop", the default) or is reported while the run goes on
("warn"); every engine locates the same crossing; a periodic configuration wraps and never leaves."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import warnings

import dcml
import pytest
from dcml import scenario as S
from dcml.simulation import LimitError, LimitWarning, SimulationError, Trajectory, simulate
from dcml.simulation.limits import show

from .models import LIMITED_CAR as CAR

# An algebraic configuration with limits (a validity constraint): h = sin(a) leaves [-0.5, 0.5] at a = pi/6.
ARM = """
BEGIN Arm
ACTION : w in [-1, 1];
CONFIG : a, h in [-0.5, 0.5], spin periodic in [0, 1);
d(a) = w;
h = sin(a);
d(spin) = 10 * w;
END;
"""

START = {"x": 0, "y": 0, "theta": 0, "phi": 0}
#: (engine, method): the native engine's three integrators, SciPy's RK45 and the NumPy RK4
ENGINES = [("native", "RK45"), ("scipy", "RK45"), ("native", "RK4"), ("scipy", "RK4"), ("native", "DOP853")]
ENGINE_IDS = ["native-rk45", "scipy-rk45", "native-rk4", "numpy-rk4", "native-dop853"]


def model(text: str = CAR):
    return dcml.loads(text).models[0]


def run(text, x0, actions, t_end, engine, method, **options) -> Trajectory:
    outputs = options.pop("outputs", 0.05)
    return simulate(model(text), x0, actions, t_end, engine=engine, method=method, outputs=outputs, **options)


# -- refused before the run -------------------------------------------------------------------------
def test_numbers_are_shown_exactly():
    assert [show(v) for v in (-0.8000001, -0.8, 2.0, 0.1, 1e-7, 1e300, math.inf)] == [
        "-0.8000001",
        "-0.8",
        "2",
        "0.1",
        "1e-07",
        "1e+300",
        "inf",
    ]


@pytest.mark.parametrize("engine", ["native", "scipy"])
def test_a_start_outside_a_configurations_limits_is_refused(engine):
    with pytest.raises(SimulationError) as caught:
        simulate(model(), {**START, "phi": -0.6000001}, {"v": 0.5, "w": 0}, 1.0, engine=engine)
    assert caught.value.message == (
        "x0: -0.6000001 is outside the limits [-0.6, 0.6] of `phi`; start inside them"
        " (or change the limits in the model)"
    )
    assert not isinstance(caught.value, LimitError)


def test_a_computed_start_outside_an_algebraic_configurations_limits_is_refused():
    with pytest.raises(
        SimulationError, match=r"x0: the computed 0\.5646424733950354 is outside the limits \[-0\.5, 0\.5\] of `h`"
    ):
        simulate(model(ARM), {"a": 0.6, "spin": 0}, {"w": 0}, 1.0)


def test_a_constant_or_expression_action_outside_its_limits_is_refused():
    with pytest.raises(
        SimulationError, match=r"^actions: -0\.8000001 is outside the limits \[-0\.8, 0\.8\] of the action `v`;"
    ):
        simulate(model(), START, {"v": -0.8000001, "w": 0}, 1.0)
    with pytest.raises(SimulationError, match=r"^actions: `v` = `0\.9 \+ t` is 0\.9 at t = 0, outside its limits"):
        simulate(model(), START, {"v": "0.9 + t", "w": 0}, 1.0)
    schedule = [(0.5, {"v": 0.5, "w": 0}), (math.inf, {"v": 0.85, "w": 0})]
    with pytest.raises(
        SimulationError, match=r"^schedule segment 2: 0\.85 is outside the limits \[-0\.8, 0\.8\] of the action `v`"
    ):
        simulate(model(), START, schedule, 1.0)


def test_on_limit_takes_one_of_its_words():
    with pytest.raises(SimulationError, match=r"on_limit='halt': choose one of 'stop', 'warn', 'ignore'"):
        simulate(model(), START, {"v": 0.5, "w": 0}, 1.0, on_limit="halt")
    with pytest.raises(SimulationError, match=r"on_limit=\['stop'\]"):
        simulate(model(), START, {"v": 0.5, "w": 0}, 1.0, on_limit=["stop"])


# -- during the run ---------------------------------------------------------------------------------
@pytest.mark.parametrize(("engine", "method"), ENGINES, ids=ENGINE_IDS)
def test_an_expression_action_that_leaves_its_limits_stops_the_run_at_the_crossing(engine, method):
    """`v = 2*sin(t)` with `v in [-0.8, 0.8]` reaches 0.8 at t = asin(0.4) (it ran with |v| = 1.995 before)."""
    with pytest.raises(LimitError) as caught:
        run(CAR, START, {"v": "2*sin(t)", "w": 0}, 5.0, engine, method)
    error = caught.value
    assert error.crossing.limit.name == "v" and error.crossing.limit.kind == "action"
    assert error.crossing.time == pytest.approx(math.asin(0.4), abs=1e-6)
    assert error.message.startswith("the action `v` leaves its limits [-0.8, 0.8] at t = 0.411517 s: the run stops")
    trajectory = error.trajectory
    assert trajectory.t[-1] == error.crossing.time and trajectory.crossings == (error.crossing,)
    assert trajectory["v"][-1] == pytest.approx(0.8, abs=1e-6)
    assert max(abs(trajectory["v"])) <= 0.8 + 1e-6
    assert list(trajectory.t) == sorted(trajectory.t) and trajectory.t[-2] < trajectory.t[-1]


@pytest.mark.parametrize(("engine", "method"), ENGINES, ids=ENGINE_IDS)
def test_with_warn_the_run_goes_on_and_every_value_that_left_is_reported(engine, method):
    with warnings.catch_warnings(record=True) as heard:
        warnings.simplefilter("always")
        trajectory = run(CAR, START, {"v": "2*sin(t)", "w": 0.25}, 3.0, engine, method, on_limit="warn")
    assert trajectory.t[-1] == 3.0 and max(abs(trajectory["v"])) > 1.99
    v, phi = trajectory.crossings
    assert (v.limit.name, phi.limit.name) == ("v", "phi")
    assert v.time == pytest.approx(math.asin(0.4), abs=1e-6)
    assert phi.time == pytest.approx(2.4, abs=1e-6)  # phi = 0.25 t reaches 0.6
    assert [str(w.message) for w in heard if w.category is LimitWarning] == [v.message, phi.message]
    assert phi.message == "the configuration `phi` leaves its limits [-0.6, 0.6] at t = 2.4 s"
    assert all(w.filename == __file__ for w in heard)  # shown where simulate was called


def test_the_engines_report_the_same_crossing():
    times = {}
    for engine, method in ENGINES:
        with pytest.raises(LimitError) as caught:
            outputs = 0.01 if method == "RK4" else None  # every solver step, or RK4's fixed one
            run(CAR, START, {"v": 0.5, "w": "0.3 * cos(t) + 0.2"}, 10.0, engine, method, outputs=outputs)
        times[engine, method] = caught.value.crossing.time
        assert caught.value.crossing.limit.name == "phi"
    exact = times["scipy", "RK45"]
    assert all(t == pytest.approx(exact, abs=1e-7) for t in times.values()), times


@pytest.mark.parametrize(("engine", "method"), ENGINES, ids=ENGINE_IDS)
def test_a_segment_whose_expression_starts_outside_stops_at_its_switch(engine, method):
    schedule = [(1.0, {"v": "0.5", "w": 0}), (math.inf, {"v": "0.9 + 0 * t", "w": 0})]
    with pytest.raises(LimitError) as caught:
        run(CAR, START, schedule, 3.0, engine, method)
    assert caught.value.crossing.time == 1.0 and caught.value.crossing.value == pytest.approx(0.9)
    assert caught.value.trajectory.t[-1] == 1.0 and caught.value.trajectory["v"][-1] == pytest.approx(0.9)


@pytest.mark.parametrize(("engine", "method"), ENGINES, ids=ENGINE_IDS)
def test_an_algebraic_configuration_is_judged_as_computed(engine, method):
    with pytest.raises(LimitError) as caught:
        run(ARM, {"a": 0, "spin": 0}, {"w": 1}, 2.0, engine, method)
    crossing = caught.value.crossing
    assert (crossing.limit.name, crossing.limit.kind) == ("h", "configuration")
    assert crossing.time == pytest.approx(math.pi / 6, abs=1e-6)
    assert caught.value.trajectory["h"][-1] == pytest.approx(0.5, abs=1e-6)


@pytest.mark.parametrize(("engine", "method"), ENGINES, ids=ENGINE_IDS)
def test_a_periodic_configuration_wraps_and_never_leaves(engine, method):
    """`spin periodic in [0, 1)` turns four times: wrapped, not a limit left."""
    trajectory = run(ARM, {"a": 0, "spin": 0.5}, {"w": 0.4}, 1.0, engine, method)
    assert trajectory.crossings == () and trajectory.t[-1] == 1.0
    assert min(trajectory["spin"]) >= 0 and max(trajectory["spin"]) < 1


def test_ignore_watches_and_refuses_nothing():
    trajectory = simulate(model(), {**START, "phi": 0.7}, {"v": "2*sin(t)", "w": 0}, 2.0, on_limit="ignore")
    assert trajectory.crossings == () and max(trajectory["v"]) > 1.8


# -- scenarios and the command line -----------------------------------------------------------------
SCENARIO = """
[model]
file = "car.dcml"

[initial]
x = 0
y = 0
theta = 0
phi = 0

[actions]
v = "2*sin(t)"
w = 0

[simulation]
t_end = 5
dt = 0.1
"""


def scenario_file(folder, text: str = SCENARIO):
    (folder / "car.dcml").write_text(CAR, encoding="utf-8")
    path = folder / "s.toml"
    path.write_text(text, encoding="utf-8")
    return path


def bind(folder, text: str = SCENARIO) -> S.Setup:
    scenario = S.read(scenario_file(folder, text))
    return S.bind_simulation(
        scenario, S.choose_model(scenario, list(dcml.load(folder / "car.dcml").models), "car.dcml")
    )


def test_the_scenario_sets_the_policy(tmp_path):
    assert bind(tmp_path).on_limit == "stop"
    assert bind(tmp_path, SCENARIO + 'on_limit = "warn"\n').on_limit == "warn"
    with pytest.raises(S.ScenarioError, match=r"simulation\.on_limit: unknown value `stopp`; did you mean `stop`?"):
        bind(tmp_path, SCENARIO + 'on_limit = "stopp"\n')


def test_a_scenario_start_or_action_outside_the_limits_is_refused_exactly(tmp_path):
    with pytest.raises(S.ScenarioError) as caught:
        bind(tmp_path, SCENARIO.replace("phi = 0", "phi = 0.6000001"))
    assert caught.value.message.endswith(
        "s.toml: initial.phi: 0.6000001 is outside the limits [-0.6, 0.6] of `phi`; start inside them (or change"
        " the limits in the model)"
    )
    with pytest.raises(S.ScenarioError, match=r"actions\.v: -0\.8000001 is outside the limits \[-0\.8, 0\.8\]"):
        bind(tmp_path, SCENARIO.replace('v = "2*sin(t)"', "v = -0.8000001"))


def dcml_simulate(*args: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "dcml.cli.main", "simulate", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def test_the_command_stops_at_the_crossing_writes_the_run_so_far_and_fails(tmp_path):
    scenario_file(tmp_path)
    out = tmp_path / "run.csv"
    result = dcml_simulate(
        "car.dcml", "--x0", "x=0", "y=0", "theta=0", "phi=0", "-u", "v=2*sin(t)", "w=0", "--t", "5", "-o", str(out),
        cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 1
    assert result.stdout.startswith("Car (car.dcml): stopped at t = 0.411517 s (of 5 s): a limit was left\n")
    assert "\n  stopped: the action `v` leaves its limits [-0.8, 0.8] at t = 0.411517 s: the run stops" in result.stdout
    assert result.stderr == (
        "dcml simulate: error: stopped: the action `v` leaves its limits [-0.8, 0.8] at t = 0.411517 s: the run"
        ' stops there (on_limit = "warn", or --on-limit warn, lets it go on)\n'
    )
    written = Trajectory.from_csv(out, model(CAR))
    assert written.t[-1] == pytest.approx(math.asin(0.4), abs=1e-6) and max(abs(written["v"])) <= 0.8 + 1e-6


def test_the_command_warns_and_goes_on(tmp_path):
    path = scenario_file(tmp_path)
    result = dcml_simulate("--scenario", str(path), "--on-limit", "warn", cwd=tmp_path)
    assert (result.returncode, result.stderr) == (0, "")
    assert result.stdout.splitlines()[0].endswith("): simulated to t = 5 s")
    assert "\n  warning: the action `v` leaves its limits [-0.8, 0.8] at t = 0.411517 s\n" in result.stdout
    result = dcml_simulate("--scenario", str(path), "--on-limit", "warn", "--format", "json", cwd=tmp_path)
    summary = json.loads(result.stdout)
    assert summary["stopped"] is None and summary["limits_left"] == [
        "the action `v` leaves its limits [-0.8, 0.8] at t = 0.411517 s"
    ]


def test_the_editors_simulate_shows_the_run_up_to_the_crossing_and_why(tmp_path, capsys):
    """The motion job (dcml.simulate in an editor) draws the run so far and says why it stopped."""
    import threading

    from dcml.jobs import motion_child as motion_job

    path = scenario_file(tmp_path)
    model_path = tmp_path / "car.dcml"
    job = {
        "kind": "simulate",
        "uri": model_path.as_uri(),
        "path": str(model_path),
        "text": CAR,
        "model": "Car",
        "scenario": str(path),
        "at": None,
        "outDir": str(tmp_path / "out"),
    }
    result = motion_job.simulate(job, threading.Event())
    capsys.readouterr()  # the job's progress messages
    text = json.dumps(result)
    assert "stopped at t = 0.411517 s (of 5 s): a limit was left" in text
    assert "stopped: the action `v` leaves its limits [-0.8, 0.8] at t = 0.411517 s" in text
    csv = next((tmp_path / "out").glob("*.csv"))
    assert Trajectory.from_csv(csv, model(CAR)).t[-1] == pytest.approx(math.asin(0.4), abs=1e-6)


def test_the_command_line_and_the_editors_child_report_one_run(tmp_path, capsys):
    """`dcml simulate` and the editors' simulate run the same job (`dcml.jobs.simulate`): the same
    summary of the same run, stopped at the same crossing, but for the file's name and the time."""
    import threading

    from dcml.cli.main import main
    from dcml.jobs import motion_child

    path = scenario_file(tmp_path)
    model_path = tmp_path / "car.dcml"
    assert main(["simulate", "--scenario", str(path), "--format", "json"]) == 1  # stopped at a limit
    printed = json.loads(capsys.readouterr().out)
    job = {"kind": "simulate", "uri": model_path.as_uri(), "path": str(model_path), "text": CAR, "model": "Car"}
    result = motion_child.simulate({**job, "scenario": str(path), "outDir": str(tmp_path / "out")}, threading.Event())
    capsys.readouterr()
    shown = result["details"]
    assert printed["stopped"] and printed["stopped"] == shown["stopped"]
    for key in ("file", "written", "wall_time"):
        printed.pop(key), shown.pop(key)
    assert printed == shown


@pytest.mark.parametrize("engine", ["native", "scipy"])
def test_the_crossing_is_located_from_the_step_that_left_between_two_outputs(engine):
    """Sparse outputs (every 2 s) hold many solver steps: the crossing is located from the start of
    the step that left, not from the last output."""
    with pytest.raises(LimitError) as caught:
        run(CAR, START, {"v": 0.5, "w": "0.3 * cos(t) + 0.2"}, 10.0, engine, "RK45", outputs=2.0)
    with pytest.raises(LimitError) as dense:
        run(CAR, START, {"v": 0.5, "w": "0.3 * cos(t) + 0.2"}, 10.0, "scipy", "RK45", outputs=None)
    assert caught.value.crossing.time == pytest.approx(dense.value.crossing.time, abs=1e-7)
    assert caught.value.trajectory["phi"][-1] == pytest.approx(0.6, abs=1e-7)
