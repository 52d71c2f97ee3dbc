"""`dcml track` with an `[uncertainty]` table (or `--runs N`): after the nominal loop, the Monte Carlo
of the open loop and the closed loop of the law it made, its summary lines, the fan plot beside the
plot (or at `--fan`), the figures in the JSON; each bad combination one line, nothing written."""

from __future__ import annotations

import json
import textwrap

import pytest
from dcml.jobs import track as job
from dcml.jobs.plan import load

from .helpers import EXAMPLES, dcml_cli, require_ompl, scenario
from .straight_line import LINE_SCENARIO

UNCERTAINTY = textwrap.dedent(
    """
    [uncertainty]
    runs = 200
    seed = 1
    [uncertainty.params]
    r = { uniform = [0.97, 1.03], relative = true }
    [uncertainty.initial]
    theta = { normal = 0.02 }
    """
)


def test_the_job_s_study_of_the_law_it_made_reaches_the_goal_where_the_open_loop_misses_it(tmp_path):
    s, model = load(scenario(tmp_path, LINE_SCENARIO + UNCERTAINTY))
    assert job.wants_study(s, None) and job.wants_study(s, 5)
    tracked = job.track(s, model)
    study = job.study(s, model, tracked, runs=100, engine="numpy")
    opened, closed = study.loop("open loop"), study.loop("closed loop")
    assert study.runs == 100 and study.engine == "numpy"
    assert opened.success_share < 0.6 and closed.success_share == 1.0
    assert set(opened.summary()["failures"]) == {"missed the goal region"}
    assert closed.position.p95[-1] < 0.2 * opened.position.p95[-1]


def test_the_command_prints_the_study_writes_the_fan_beside_the_plot_and_gives_the_figures(tmp_path):
    path = scenario(tmp_path, LINE_SCENARIO + UNCERTAINTY)
    picture = tmp_path / "out" / "line.svg"
    done = dcml_cli("track", "--scenario", str(path), "--plot", str(picture), "--runs", "60")
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    lines = done.stdout.splitlines()
    study = next(line for line in lines if line.startswith("  robustness: "))
    assert study.startswith("  robustness: 60 runs (seed 1, delay 0 steps, ")
    assert ", closed loop 100 % " not in study and study.endswith("closed loop 100 %")
    opened = next(line for line in lines if line.startswith("    open loop: final position error mean "))
    assert "failed: " in opened and "missed the goal region" in opened
    assert any(line.startswith("    closed loop: final position error mean ") for line in lines)
    fan = tmp_path / "out" / "line-fan.svg"
    assert f"  wrote {picture}" in lines and f"  wrote {fan}" in lines
    assert b"<svg" in fan.read_bytes()[:400]

    other = tmp_path / "fan.png"
    as_json = dcml_cli("track", "--scenario", str(path), "--format", "json", "--fan", str(other))
    assert as_json.returncode == 0, as_json.stderr
    summary = json.loads(as_json.stdout)
    robustness = summary["robustness"]
    assert robustness["runs"] == 200 and set(robustness["loops"]) == {"open loop", "closed loop"}
    closed = robustness["loops"]["closed loop"]
    assert closed["success_share"] == 1.0 and robustness["loops"]["open loop"]["success_share"] < 0.6
    assert set(closed["position_error"]["final"]) == {"mean", "p95", "worst"}
    assert summary["written"] == {"fan": str(other)} and other.read_bytes().startswith(b"\x89PNG")


def test_without_an_uncertainty_table_there_is_no_study_unless_runs_are_given(tmp_path):
    path = scenario(tmp_path, LINE_SCENARIO)
    plain = dcml_cli("track", "--scenario", str(path), "--format", "json")
    assert plain.returncode == 0, plain.stderr
    assert "robustness" not in json.loads(plain.stdout)
    runs = dcml_cli("track", "--scenario", str(path), "--format", "json", "--runs", "3")
    study = json.loads(runs.stdout)["robustness"]  # no spread: every run is the nominal one
    assert study["runs"] == 3 and study["loops"]["open loop"]["success_share"] == 1.0


@pytest.mark.parametrize(
    ("table", "args", "expected"),
    [
        (
            "",
            ["--fan", "{tmp}/fan.png"],
            "--fan {tmp}/fan.png: there is no Monte Carlo to draw; add an [uncertainty] table or give --runs N",
        ),
        (UNCERTAINTY, ["--runs", "0"], "--runs 0: give a whole number of runs from 1 to 1,000,000"),
        (UNCERTAINTY, ["--fan", "{tmp}/fan.pdf"], "--fan {tmp}/fan.pdf: a plot is written as .png or .svg"),
        (
            UNCERTAINTY,
            ["--plot", "{tmp}/same.png", "--fan", "{tmp}/same.png"],
            "{tmp}/same.png: the fan plot would overwrite another output; give --fan another name",
        ),
        (UNCERTAINTY, ["--fan", "{tmp}/s.toml"], "--fan {tmp}/s.toml: a plot is written as .png or .svg"),
    ],
    ids=["fan-without-study", "runs-0", "fan-pdf", "fan-is-plot", "fan-is-scenario"],
)
def test_a_bad_combination_is_one_line_and_nothing_is_written(tmp_path, table, args, expected):
    path = scenario(tmp_path, LINE_SCENARIO + table)
    before = sorted(p.name for p in tmp_path.iterdir())
    done = dcml_cli("track", "--scenario", str(path), *(a.format(tmp=tmp_path) for a in args))
    assert done.returncode == 2, done.stdout
    assert done.stderr == f"dcml track: error: {expected.format(tmp=tmp_path)}\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_bad_uncertainty_value_is_one_line_naming_its_key(tmp_path):
    path = scenario(tmp_path, LINE_SCENARIO + UNCERTAINTY.replace("r = { uniform", "z = { uniform"))
    done = dcml_cli("track", "--scenario", str(path))
    assert done.returncode == 1, done.stdout
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.startswith(f"dcml track: error: {path}: uncertainty.params.z: ")


def test_the_bart_corridor_plan_holds_closed_loop_and_fails_open_loop():
    """examples/bart-robust.toml (the README's figures, at 200 runs): the open loop drifts into the
    chassis constraint and the obstacles, the LQR stays within millimetres of the plan."""
    require_ompl()
    s, model = load(EXAMPLES / "bart-robust.toml")
    study = job.study(s, model, job.track(s, model), runs=200)
    opened, closed = (study.loop(name).summary() for name in ("open loop", "closed loop"))
    assert opened["success_share"] == 0.0 and closed["success_share"] > 0.1
    assert opened["position_error"]["final"]["p95"] > 0.1
    assert closed["position_error"]["peak"]["worst"] < 0.01 and closed["position_error"]["final"]["worst"] < 1e-4
    assert set(closed["failures"]) <= {"constraint broken"}  # the plan rides that constraint's limits
