"""`dcml track` on scenarios: a parking plan tracked from an offset start, a schedule's reference,
the CSV, the plot and the JSON summary, and every bad [track] value as one line naming its key and
the fix (exit status 1, no traceback, nothing written)."""

from __future__ import annotations

import json
import textwrap

import pytest
from dcml import scenario as scenarios
from dcml.control import tracking_plot
from dcml.jobs import track as job

from .helpers import EXAMPLES, dcml_cli, require_ompl, scenario

CIRCLE = textwrap.dedent(
    """
    [model]
    file = "differential-drive.dcml"
    [initial]
    x = 0
    y = 0
    theta = 0
    [actions]
    u_l = 4
    u_r = 6
    [simulation]
    t_end = 16
    dt = 0.1
    [track]
    offset = { x = 0.1, y = -0.05, theta = 0.3 }
    t_end = 20
    """
)


def parking(time_limit: float = 1) -> str:
    """The differential drive across the room (examples/differential-drive-plan.toml), planned
    quickly (seeded, no optimization), then tracked from 7 cm off."""
    text = (EXAMPLES / "differential-drive-plan.toml").read_text()
    text = text.replace("time_limit = 3 ", f"time_limit = {time_limit} ")
    text = text.replace("seed = 1\n", "seed = 1\noptimize = false\n", 1)
    return text + "\n[track]\noffset = { x = 0.05, y = -0.05, theta = 0.2 }\n"


def test_a_parking_plan_is_tracked_to_its_goal_from_an_offset_start(tmp_path):
    require_ompl()
    path = scenario(tmp_path, parking())
    result = job.track_scenario(path)
    summary = result.summary()
    assert summary["reference"] == "plan" and summary["plan"]["solved"]
    assert summary["plane_error"]["start"] == pytest.approx(0.0707, abs=1e-4)
    assert summary["plane_error"]["final"] < 2e-3  # at the plan's end, in its goal
    assert abs(summary["final_error"]["theta"]) < 0.01
    assert summary["plane_error"]["max"] < 1.5 * summary["plane_error"]["start"]  # a short transient only
    assert summary["dt"] == 0.1 and summary["substeps"] == 4  # the plan's step and substeps
    assert [kind for kind, _ in result.drawing["obstacles"]] == ["circle", "box"]  # drawn under the loop
    assert 'id="PolyCollection_1"' in tracking_plot.render(result, "svg").decode()


def test_the_command_writes_a_summary_a_csv_and_a_plot(tmp_path):
    path = scenario(tmp_path, CIRCLE)
    out, picture = tmp_path / "out" / "track.csv", tmp_path / "out" / "track.svg"
    done = dcml_cli("track", "--scenario", str(path), "-o", str(out), "--plot", str(picture))
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    lines = done.stdout.splitlines()
    assert lines[0].startswith("DifferentialDrive (") and "tracked the schedule with a time-varying LQR" in lines[0]
    assert "160 steps of 0.1 s (4 RK4 substeps each) to t = 16 s; closed loop to t = 20 s" in lines[1]
    assert f"  wrote {out}" in lines and f"  wrote {picture}" in lines
    header = out.read_text().splitlines()[0].split(",")
    assert header[:6] == ["t", "x", "y", "theta", "u_l", "u_r"] and "ref.x" in header and "err.theta" in header
    assert len(out.read_text().splitlines()) == 1 + 201
    assert picture.read_text().startswith("<?xml")
    as_json = dcml_cli("track", "--scenario", str(path), "--format", "json", "--engine", "numpy")
    summary = json.loads(as_json.stdout)
    assert summary["engine"] == "numpy" and summary["plane_error"]["final"] < 1e-4
    assert summary["written"] == {}


BAD = [
    ("[track]\nq = { x = 1 }\n", "track.q: unknown key in [track]; did you mean `Q`?"),
    ("[track]\ndt = 0\n", "track.dt: must be greater than 0, not 0; write e.g. dt = 0.1"),
    ("[track]\nsubsteps = 0\n", "track.substeps: must be between 1 and 1000, not 0"),
    ('[track]\nreference = "plans"\n', "track.reference: unknown value `plans`; did you mean `plan`?"),
    ("[track]\nR = { u_l = 0 }\n", "track.R.u_l: a weight must be greater than 0, not 0"),
    ("[track]\nQ = { x = -1 }\n", "track.Q.x: a weight must be 0 or more, not -1"),
    ("[track]\nQ = { z = 1 }\n", "track.Q.z: `DifferentialDrive` has no configuration `z`"),
    ("[track]\nR = { x = 1 }\n", "track.R.x: `x` is a configuration, not an action; weigh configurations in Q"),
    ("[track]\noffset = { u_l = 1 }\n", "track.offset.u_l: `u_l` is an action, not a configuration"),
    ("[track]\noffset = 0.1\n", "track.offset: must be a table of name = number; write e.g. offset = { x = 0.1 }"),
    ("[track]\nt_end = 5\n", "track.t_end: t_end = 5 s ends before the reference, at 16 s"),
    ('[track]\nreference = "plan"\n', "track.reference: is `plan`, but the scenario has no [plan] table"),
    ('[track]\nengine = "gpu"\n', "track.engine: unknown value `gpu`"),
    ("[track]\nt_end = 20\nsettle = 1\n", "track.settle: is given with t_end: they both say when the loop ends"),
    ("[track]\nsettle = -1\n", "track.settle: must be 0 or more, not -1"),
    ("[track]\ndt = 1e-5\n", "track.dt: 16 s in steps of 1e-05 s is 1,600,000 steps, more than a reference holds"),
]


@pytest.mark.parametrize(("table", "expected"), BAD, ids=[e.split(":")[0] + str(i) for i, (_, e) in enumerate(BAD)])
def test_a_bad_track_value_is_one_line_naming_its_key_and_the_fix(tmp_path, table, expected):
    text = CIRCLE.replace("[track]\noffset = { x = 0.1, y = -0.05, theta = 0.3 }\nt_end = 20\n", table)
    path = scenario(tmp_path, text)
    out = tmp_path / "never.csv"
    done = dcml_cli("track", "--scenario", str(path), "-o", str(out))
    assert done.returncode == 1, done.stdout
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.startswith(f"dcml track: error: {path}: ")
    assert expected in done.stderr
    assert not out.exists()


def test_an_algebraic_offset_names_the_differential_configurations(tmp_path):
    text = (EXAMPLES / "bart-s-curve.toml").read_text()
    path = scenario(tmp_path, text + "\n[track]\noffset = { x = 0.1 }\n")
    with pytest.raises(scenarios.ScenarioError) as error:
        job.track_scenario(path)
    assert error.value.key == "track.offset.x"
    assert "is an algebraic configuration, computed from the others" in error.value.message
    assert "offset the differential ones (x_front, y_front, phi_front, x_rear, y_rear, phi_rear)" in error.value.message


def test_bart_tracks_its_s_curve_from_an_offset_start(tmp_path):
    text = (EXAMPLES / "bart-s-curve.toml").read_text()
    path = scenario(tmp_path, text + "\n[track]\noffset = { y_front = 0.1, y_rear = 0.1 }\n")
    summary = job.track_scenario(path).summary()
    assert summary["plane"] == ["x", "y"]  # the body's centre, computed
    assert summary["plane_error"]["start"] == pytest.approx(0.1)
    assert summary["plane_error"]["final"] < 1e-2


def test_the_bart_corridor_example_is_tracked_from_its_offset_start():
    require_ompl()
    result = job.track_scenario(EXAMPLES / "bart-track.toml")
    summary = result.summary()
    assert summary["plan"]["solved"] and summary["t_end"] == pytest.approx(summary["reference_end"] + 5)
    assert summary["plane_error"]["start"] == pytest.approx(0.05)
    assert summary["plane_error"]["final"] < 1e-3 and summary["plane_error"]["end"] < 1e-3
    assert max(abs(v) for v in summary["end_error"].values()) < 1e-3
    assert summary["weights"]["Q"]["x_front"] == 25
    # the plan's controls simulated again on the law's steps are the plan's path, to rounding
    assert summary["plan"]["reference_deviation"]["on_steps"] < 1e-9
    assert summary["plan"]["reference_deviation"]["end"] < 1e-9


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--seed", "-1"], "--seed -1: give a whole number from 0 to 2147483647"),
        (["--time", "0"], "--time 0: give the time limit in seconds, > 0 and at most a day (86400)"),
    ],
)
def test_a_plans_time_and_seed_are_checked_as_dcml_plan_checks_them(option, message):
    done = dcml_cli("track", "--scenario", str(EXAMPLES / "bart-track.toml"), *option)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.strip() == f"dcml track: error: {message}"
