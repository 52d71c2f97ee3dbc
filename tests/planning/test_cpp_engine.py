"""The C++ engine (`engine = "cpp"`): the whole plan in C++ against the system's OMPL, with the native
engine's step and validity, so the same independent check passes its plans; every OMPL control planner
(SST too, which the Python wheel cannot construct); a seed repeats a plan in one process; stopping keeps
the best path; `auto` falls back, saying why, without a C++ compiler; its validity and goal distance
are `PlanningProblem.valid`'s and `goal_distance`'s."""

from __future__ import annotations

import ctypes
import math
import random
import signal
import time

import pytest
from dcml import planning
from dcml.planning import PlanError, cpp_engine
from dcml.planning.propagator import StatePropagator
from dcml.scenario import ScenarioError

from .helpers import BART, DRIVE, DRIVE_TEXT, bind, dcml_plan, plan_command, require_cpp, require_ompl, scenario


def plan(path, text=None, **options) -> planning.PlanResult:
    """Plan the scenario file `path` (or `text` written in the folder `path`)."""
    s, problem = bind(path, text)
    return planning.plan(problem, figure=s.plot, **options)


@pytest.mark.parametrize("planner", ["rrt", "kpiece"])
def test_bart_is_planned_in_cpp_and_passes_the_independent_check(planner):
    require_cpp()
    result = plan(BART, planner=planner, engine="cpp", seed=1, time_limit=30)
    assert result.engine == "cpp" and result.planner == planner
    assert result.exact and result.check.passed and result.solved, result.summary()
    assert result.check.max_deviation < 1e-6  # the same step as the check's simulation
    assert result.propagations > 0 and result.tree_size > 1 and result.drawing["tree"]
    # the path at every step of its controls (an optimized plan's steps are T/N, not the scenario's 0.1 s)
    assert len(result.path) == len(result.times) and result.times[-1] == pytest.approx(
        sum(d for _, d in result.controls)
    )


def test_auto_plans_in_cpp_where_it_works_and_the_scenario_chooses_the_engine(tmp_path):
    require_cpp()
    assert plan(DRIVE, planner="kpiece", time_limit=2).engine == "cpp"  # auto
    text = DRIVE_TEXT.replace('planner = "rrt"', 'planner = "rrt"\nengine = "native"')
    assert plan(tmp_path, text).engine == "native"
    assert plan(tmp_path, text, engine="cpp").engine == "cpp"  # the caller's wins


def test_a_seed_repeats_a_plan_in_one_process():
    require_cpp()
    first = plan(BART, planner="kpiece", engine="cpp", seed=4)
    again = plan(BART, planner="kpiece", engine="cpp", seed=4)
    other = plan(BART, planner="kpiece", engine="cpp", seed=5)
    assert first.seed == again.seed == 4 and first.note is None
    assert first.path == again.path and first.propagations == again.propagations
    assert other.path != first.path


def test_sst_constructs_and_returns_a_verified_plan(tmp_path):
    """SST is anytime: it plans to the time limit, improving its best path (the time it takes, an
    extra state of elapsed time outside the distance), and gives that."""
    require_cpp()
    result = plan(tmp_path, DRIVE_TEXT.replace("time_limit = 2", "time_limit = 1.5"), planner="sst", seed=2)
    assert result.engine == "cpp" and result.planner == "sst"
    assert result.solved and result.check.passed, result.summary()


@pytest.mark.parametrize("planner", ["est", "pdst"])
def test_every_ompl_control_planner_plans(tmp_path, planner):
    require_cpp()
    result = plan(tmp_path, DRIVE_TEXT.replace("time_limit = 2", "time_limit = 1"), planner=planner, seed=3)
    assert result.engine == "cpp" and result.propagations > 0 and result.tree_size > 1
    assert result.solved == (result.exact and result.check.passed)


def test_stopping_keeps_the_best_path_and_progress_is_heard(tmp_path):
    """A goal behind a wall across the room: no planner reaches it, so the plan ends by being stopped
    (polled from OMPL's thread), and the best path so far is still checked."""
    require_cpp()
    walled = "[[plan.obstacles]]\nbox = [1.5, -0.5, 1.6, 1.5]\n"
    hard = (
        DRIVE_TEXT.replace("x = 1.5\ny = 0.2\n", "x = 1.8\ny = 0.8\ntheta = 3\n").replace(
            "time_limit = 2", "time_limit = 60"
        )
        + walled
    )
    calls, heard = [0], []

    def stop() -> bool:
        calls[0] += 1
        return calls[0] > 5

    result = plan(
        tmp_path, hard, planner="kpiece", engine="cpp", should_stop=stop, progress=lambda f, m: heard.append(m)
    )
    assert result.stopped and result.time < 60 and not result.solved
    assert len(result.path) > 1 and result.controls  # the best path found so far
    assert heard and all(m.startswith("kpiece: ") and m.endswith(" propagations") for m in heard)


@pytest.mark.parametrize("how", ["no compiler on PATH", "CXX=/nonexistent"])
def test_without_a_cpp_compiler_auto_falls_back_and_cpp_says_why(monkeypatch, tmp_path, how):
    if how == "no compiler on PATH":
        monkeypatch.delenv("CXX", raising=False)
        monkeypatch.setenv("PATH", str(tmp_path))
    else:
        monkeypatch.setenv("CXX", "/nonexistent")
    assert "no C++ compiler" in cpp_engine.unavailable()
    with pytest.raises(PlanError, match="the cpp engine is unavailable: no C\\+\\+ compiler"):
        plan(DRIVE, engine="cpp")
    result = plan(DRIVE, planner="kpiece", time_limit=0.5)  # auto: the wheel, saying why
    assert result.engine == ("python" if how == "no compiler on PATH" else "native")
    assert "engine auto: the cpp engine is unavailable: no C++ compiler" in result.note


def test_without_ompl_headers_cpp_says_why(monkeypatch):
    monkeypatch.setattr(cpp_engine, "compiler", lambda: ["c++"])  # a compiler, found or not
    monkeypatch.setattr(cpp_engine, "PREFIXES", ("/nonexistent",))
    monkeypatch.setattr(cpp_engine, "_BUILT", {})
    assert cpp_engine.unavailable() == "the cpp engine is unavailable: OMPL's C++ headers are not installed " + (
        "(install libompl-dev)"
    )


@pytest.mark.parametrize("path", [BART, DRIVE], ids=["bart", "differential-drive"])
def test_the_engines_validity_and_goal_distance_are_the_problems(path):
    """Through an OMPL state of the engine's space (angles as SO2), random configurations are judged
    as the wheel's validity checker does (OMPL's bounds, then `PlanningProblem.valid` with the planner's
    margin), and the goal distance is `goal_distance`'s."""
    require_cpp()
    _, problem = bind(path)
    native = StatePropagator(problem, "native")
    data, keep = cpp_engine.problem_data(problem, native)
    handle = cpp_engine.library().handle
    rng = random.Random(3)
    verdicts = set()
    for _ in range(2000):
        z = [rng.uniform(low, high) for low, high in problem.state_bounds]
        if path == BART:  # the rear unit near the front one, so that the chassis constraint is sometimes kept
            z[3], z[4] = z[0] - rng.uniform(0.4, 0.6), z[1] + rng.uniform(-0.1, 0.1)
        y = native.full(z)
        inside = all(low <= v <= high for v, (low, high) in zip(z, problem.state_bounds, strict=True))
        expected = inside and problem.valid(y, 1e-4) is None  # as the wheel's validity checker (solve.py)
        assert handle.dcml_cpp_valid(ctypes.byref(data), (ctypes.c_double * len(z))(*z)) == expected, z
        verdicts.add(expected)
        distance = handle.dcml_cpp_goal_distance(ctypes.byref(data), (ctypes.c_double * len(y))(*y))
        assert distance == pytest.approx(problem.goal_distance(y), rel=1e-12, abs=1e-12)
    assert verdicts == {True, False}
    del keep


def test_a_heading_goal_is_measured_the_short_way_round(tmp_path):
    require_cpp()
    text = DRIVE_TEXT.replace("x = 1.5\ny = 0.2\n", "x = 1.5\ny = 0.2\ntheta = 3.1\n")
    _, problem = bind(tmp_path, text)
    data, keep = cpp_engine.problem_data(problem, StatePropagator(problem, "native"))
    handle = cpp_engine.library().handle
    for theta in (-3.1, 3.0, 0.0, -1.0):
        y = [1.4, 0.25, theta]
        distance = handle.dcml_cpp_goal_distance(ctypes.byref(data), (ctypes.c_double * 3)(*y))
        assert distance == pytest.approx(problem.goal_distance(y), rel=1e-12)
    assert math.isfinite(distance)
    del keep


def test_the_engine_key_is_read_and_a_wrong_one_named(tmp_path):
    _, problem = bind(tmp_path, DRIVE_TEXT.replace("[plan]\n", '[plan]\nengine = "cpp"\n'))
    assert problem.table.engine == "cpp"
    with pytest.raises(ScenarioError, match=r"plan\.engine.*unknown value `c\+\+`"):
        bind(tmp_path, DRIVE_TEXT.replace("[plan]\n", '[plan]\nengine = "c++"\n'))


def test_dcml_plan_engine_cpp(tmp_path):
    require_cpp()
    path = scenario(tmp_path, DRIVE_TEXT)
    result = dcml_plan("--scenario", str(path), "--engine", "cpp", "--planner", "kpiece", "--seed", "1")
    assert result.returncode == 0, result.stderr
    assert "propagations (cpp)" in result.stdout


def test_ctrl_c_stops_the_cpp_planner_and_the_best_path_is_written(tmp_path):
    """The plan runs on a thread of its own, so the CLI's SIGINT handler runs meanwhile and the
    planner, polling its flag, stops."""
    require_cpp()
    walled = "[[plan.obstacles]]\nbox = [1.5, -0.5, 1.6, 1.5]\n"
    path = scenario(tmp_path, DRIVE_TEXT.replace("x = 1.5\ny = 0.2\n", "x = 1.8\ny = 0.8\n") + walled)
    out = tmp_path / "best.csv"
    child = plan_command("--scenario", str(path), "--engine", "cpp", "--time", "120", "-o", str(out))
    time.sleep(4)  # started, and planning
    child.send_signal(signal.SIGINT)
    stdout, stderr = child.communicate(timeout=60)
    assert child.returncode == 1, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr
    assert "(stopped)" in stdout.splitlines()[0] and "propagations (cpp)" in stdout
    rows = out.read_text().splitlines()
    assert rows[0] == "t,x,y,theta,u_l,u_r" and len(rows) > 2


@pytest.mark.parametrize("which", ["bart", "differential-drive", "unicycle2", "turns"])
def test_both_engines_measure_the_same_distance(tmp_path, which):
    """The planners' distance is one rule on both paths: the Python wheel's compound space (OMPL's own
    distance) and the C++ engine's give `PlanningProblem.distance` for the same pairs of states —
    intervals weighted Euclidean, plus each circle's weighted short way round (BART: two headings)."""
    require_cpp()
    require_ompl()
    from dcml.planning import solve

    from .test_space import TURNS, UNICYCLE2

    if which == "bart":
        _, problem = bind(BART)
    elif which == "differential-drive":
        _, problem = bind(DRIVE)
    else:
        (tmp_path / "m.dcml").write_text(UNICYCLE2 if which == "unicycle2" else TURNS, encoding="utf-8")
        initial = "v = 0\nw = 0\n" if which == "unicycle2" else ""
        text = DRIVE_TEXT.replace('file = "differential-drive.dcml"', 'file = "m.dcml"')
        text = text.replace("theta = 0\n", f"theta = 0.5\n{initial}", 1)
        path = tmp_path / "m.toml"
        path.write_text(text, encoding="utf-8")
        _, problem = bind(path)
    ob, _, _ = solve.ompl()
    space, layout = solve.state_space(ob, problem)
    _, write = solve.access(space, layout)
    first, second = space.allocState(), space.allocState()
    data, keep = cpp_engine.problem_data(problem, StatePropagator(problem, "native"))
    handle = cpp_engine.library().handle
    n = len(problem.differential)
    rng = random.Random(5)
    for _ in range(300):
        a = [rng.uniform(low, high) for low, high in problem.state_bounds]
        b = [rng.uniform(low, high) for low, high in problem.state_bounds]
        if rng.random() < 0.3:  # nearby states, as the nearest-neighbour search compares
            b = [v + rng.uniform(-0.05, 0.05) for v in a]
            b = [min(high, max(low, v)) for v, (low, high) in zip(b, problem.state_bounds, strict=True)]
        expected = problem.distance(a, b)
        write(first, a)
        write(second, b)
        assert space.distance(first, second) == pytest.approx(expected, rel=1e-9, abs=1e-12)
        cpp = handle.dcml_cpp_distance(ctypes.byref(data), (ctypes.c_double * n)(*a), (ctypes.c_double * n)(*b))
        assert cpp == pytest.approx(expected, rel=1e-9, abs=1e-12), (a, b)
    assert any(problem.circular)
    del keep
