"""`dcml plan` as a user runs it: the summary, the CSV and the plot, exit statuses, one-line
errors, nothing written on an error, Ctrl-C stopping cleanly with the best path still written, and
an install without OMPL naming the `plan` extra."""

from __future__ import annotations

import io
import json
import os
import signal
import sys
import textwrap
import time

import pytest
from dcml.jobs import plan_scenario
from dcml.planning import MISSING_OMPL, PlanError, cpp_engine

from .helpers import BART, DRIVE_TEXT, dcml_plan, plan_command, require_ompl, scenario


def test_a_plan_gives_a_summary_a_csv_and_a_plot(tmp_path):
    require_ompl()
    path = scenario(tmp_path, DRIVE_TEXT)
    out, picture = tmp_path / "out" / "plan.csv", tmp_path / "out" / "plots" / "plan.png"  # folders made
    result = dcml_plan("--scenario", str(path), "--seed", "1", "-o", str(out), "--plot", str(picture))
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""  # no progress off a terminal, and none of the bindings' noise at exit
    lines = result.stdout.splitlines()
    assert lines[0].startswith("DifferentialDrive (") and ": solved — exact solution by rrt" in lines[0]
    engine = "cpp" if cpp_engine.unavailable() is None else "native"  # auto: cpp where it works
    assert f"propagations ({engine}), tree of" in lines[1] and "seed 1" in lines[1]
    assert "check (simulated again): passed — largest deviation" in result.stdout
    assert "(of x, y, theta), reaches the goal: yes" in result.stdout
    assert f"  wrote {out}" in lines and f"  wrote {picture}" in lines
    assert out.read_text().splitlines()[0] == "t,x,y,theta,u_l,u_r"
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_plot_of_many_obstacles_draws_them_as_images(tmp_path):
    """3,000 obstacles in an SVG: two raster images, the obstacles and their clearance (up to 2,000
    every obstacle is a vector shape, as in the example's picture), not 6,000 paths of 96 corners."""
    require_ompl()
    from dcml.planning import plan_plot as plot

    circles = "".join(
        f"[[plan.obstacles]]\ncircle = [{2 * (k % 100 + 0.5) / 100:.4f}, {0.6 + 0.3 * (k // 100) / 30:.4f}, 0.002]\n"
        for k in range(3000)
    )
    text = DRIVE_TEXT.replace("[[plan.obstacles]]\n", circles + "[[plan.obstacles]]\n", 1)
    result = plan_scenario(scenario(tmp_path, text), time_limit=0.5, seed=1)
    many = plot.render(result, "svg").decode()
    few = plot.render(plan_scenario(scenario(tmp_path, DRIVE_TEXT, "few.toml"), time_limit=0.5, seed=1), "svg")
    assert many.count("<image") == 2 and b"<image" not in few
    assert len(many) < 1_000_000, len(many)


def test_json_and_the_options_override_the_scenario(tmp_path):
    require_ompl()
    path = scenario(tmp_path, DRIVE_TEXT)
    result = dcml_plan(
        "--scenario", str(path), "--planner", "kpiece", "--time", "1.5", "--seed", "2", "--format", "json"
    )
    summary = json.loads(result.stdout)
    planner_phase = summary["phases"][0]  # the --time limit bounds the planner; the pipeline after it its work
    assert summary["planner"] == "kpiece" and summary["seed"] == 2 and planner_phase["time"] <= 1.5 + 0.5
    assert result.returncode == (0 if summary["solved"] else 1)
    assert set(summary["check"]) >= {"passed", "max_deviation", "reaches_goal", "clear_of_obstacles"}


@pytest.mark.parametrize(
    ("args", "status", "part"),
    [
        (["--plot", "out.txt"], 2, "--plot out.txt: a plot is written as .png or .svg"),
        (["--time", "-1"], 2, "--time -1: give the time limit in seconds, > 0"),
        (["--seed", "-5"], 2, "--seed -5: give a whole number from 0 to 2147483647"),
        (["--seed", "2147483648"], 2, "--seed 2147483648: give a whole number from 0 to 2147483647"),
        (["--model", "Nope"], 1, "--model: no model `Nope` in"),
    ],
)
def test_mistakes_are_one_line_and_nothing_is_written(tmp_path, args, status, part):
    path = scenario(tmp_path, DRIVE_TEXT)
    out = tmp_path / "plan.csv"
    result = dcml_plan("--scenario", str(path), "-o", str(out), *args)
    assert result.returncode == status, result.stderr
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("dcml plan: error: ") and part in line
    assert not out.exists()


def test_a_scenario_mistake_names_its_key(tmp_path):
    path = scenario(tmp_path, DRIVE_TEXT.replace("tolerance = 0.2", "tolerence = 0.2"))
    result = dcml_plan("--scenario", str(path))
    assert result.returncode == 1
    assert result.stderr.strip() == (
        f"dcml plan: error: {path}: plan.goal.tolerence: unknown configuration `tolerence` of DifferentialDrive "
        "(its configurations: x, y, theta); use one of DifferentialDrive's configurations"
    )


def test_a_missing_scenario_file_and_no_scenario_are_usage_errors(tmp_path):
    result = dcml_plan("--scenario", str(tmp_path / "none.toml"))
    assert result.returncode == 2 and "cannot read" in result.stderr
    result = dcml_plan()
    assert result.returncode == 2 and "--scenario" in result.stderr


def test_ctrl_c_stops_the_planner_and_the_best_path_is_written(tmp_path):
    """BART's corridor walled off before its end: no planner finishes before the Ctrl-C (KPIECE over
    the SO(2) state space solves the open corridor within the 6 s)."""
    require_ompl()
    out = tmp_path / "best.csv"
    walled = scenario(
        tmp_path, BART.read_text(encoding="utf-8") + "\n[[plan.obstacles]]\nbox = [5.0, -1.2, 5.1, 1.2]\n"
    )
    child = plan_command(
        "--scenario", str(walled), "--planner", "kpiece", "--time", "120", "--engine", "native", "-o", str(out)
    )
    time.sleep(6)  # started, and planning
    started = time.monotonic()
    child.send_signal(signal.SIGINT)
    stdout, stderr = child.communicate(timeout=60)
    assert time.monotonic() - started < 30
    assert child.returncode in (0, 1), stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr
    assert "(stopped)" in stdout.splitlines()[0]
    rows = out.read_text().splitlines()
    assert rows[0].startswith("t,x,y,theta,x_front") and len(rows) > 2


NO_OMPL = textwrap.dedent(
    """
    import sys

    class NoOmpl:
        '''Acts as if OMPL were not installed (no `plan` extra).'''

        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] == "ompl":
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            return None

    sys.meta_path.insert(0, NoOmpl())
    """
)


def test_without_ompl_the_plan_extra_is_named(tmp_path):
    (tmp_path / "sitecustomize.py").write_text(NO_OMPL)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    path = scenario(tmp_path, DRIVE_TEXT)
    result = dcml_plan("--scenario", str(path), "-o", str(tmp_path / "out.csv"), env=env)
    assert result.returncode == 2, result.stderr
    assert result.stderr.strip() == f"dcml plan: error: {MISSING_OMPL}"
    assert "pip install -e '.[plan]'" in MISSING_OMPL and "`plan` extra" in MISSING_OMPL
    assert not (tmp_path / "out.csv").exists()


def test_without_ompl_the_api_raises_plan_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ompl", None)  # `import ompl` now fails
    with pytest.raises(PlanError) as caught:
        plan_scenario(scenario(tmp_path, DRIVE_TEXT))
    assert caught.value.message == MISSING_OMPL


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize("stream", [io.StringIO, _Terminal])
def test_progress_is_drawn_on_a_terminal_only(monkeypatch, stream):
    from dcml.planning.progress import TerminalBar

    err = stream()
    monkeypatch.setattr(sys, "stderr", err)
    with TerminalBar() as bar:
        bar(0.5, "rrt: 100 propagations")
    shown = err.getvalue()
    assert ("rrt: 100 propagations" in shown and "50%" in shown) if stream is _Terminal else shown == ""


def test_without_a_c_compiler_the_python_propagator_plans(tmp_path):
    require_ompl()
    env = {**os.environ, "CC": str(tmp_path / "no-such-cc")}
    path = scenario(tmp_path, DRIVE_TEXT)
    result = dcml_plan("--scenario", str(path), "--seed", "2", "--format", "json", env=env)
    summary = json.loads(result.stdout)
    assert summary["engine"] == "python" and summary["propagations"] > 0
    assert result.returncode == (0 if summary["solved"] else 1)
    result = dcml_plan("--scenario", str(path), "--engine", "native", env=env)
    assert result.returncode == 1 and "the native engine is unavailable: no C compiler" in result.stderr


def test_the_cpp_engine_plans_without_the_ompl_wheel(tmp_path):
    """With `ompl` unimportable, `engine = "cpp"` (the scenario's, or --engine) plans and is verified:
    OMPL's Python wheel is imported only on the wheel's path; the wheel's engines still name the extra."""
    from .helpers import require_cpp

    require_cpp()
    (tmp_path / "sitecustomize.py").write_text(NO_OMPL)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    text = DRIVE_TEXT.replace("[plan]\n", '[plan]\nengine = "cpp"\noptimize = false\n')
    path = scenario(tmp_path, text)
    result = dcml_plan("--scenario", str(path), "--seed", "1", "-o", str(tmp_path / "out.csv"), env=env)
    assert result.returncode == 0, result.stderr
    assert ": solved — exact solution by rrt" in result.stdout and "propagations (cpp)" in result.stdout
    assert "check (simulated again): passed" in result.stdout and (tmp_path / "out.csv").exists()
    plain = scenario(tmp_path, DRIVE_TEXT.replace("[plan]\n", "[plan]\noptimize = false\n"), "plain.toml")
    result = dcml_plan("--scenario", str(plain), "--engine", "cpp", "--seed", "1", env=env)
    assert result.returncode == 0 and "propagations (cpp)" in result.stdout, result.stderr
    result = dcml_plan("--scenario", str(path), "--engine", "native", env=env)  # the caller's engine wins
    assert result.returncode == 2 and result.stderr.strip() == f"dcml plan: error: {MISSING_OMPL}"
