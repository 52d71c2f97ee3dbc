"""Planning end to end with OMPL: the examples are solved for most seeds and every solution passes
the independent check; a seed repeats a plan (in a new process: OMPL takes one seed per process);
the native and Python propagators agree; the check catches a bad plan; stopping keeps the best path;
what this OMPL build lacks is refused clearly."""

from __future__ import annotations

import json
import math
import random

import pytest
from dcml.jobs import plan_scenario
from dcml.planning import PlanError, cpp_engine
from dcml.planning.independent_check import check
from dcml.planning.propagator import StatePropagator
from dcml.scenario import ScenarioError

from .helpers import BART, DRIVE, DRIVE_TEXT, bind, bound, plan_command, require_ompl, scenario

SEEDS = (1, 2, 3, 4, 5)
#: Who plans under `auto`: the C++ engine where it works (libompl-dev and a C++ compiler), else the wheel.
ENGINE = "cpp" if cpp_engine.unavailable() is None else "native"


@pytest.fixture(autouse=True)
def _ompl():
    require_ompl()


def plans(path, seeds, folder) -> list[tuple[int, dict, str]]:
    """`dcml plan --format json` once per seed, each in its own process (OMPL takes one seed per
    process), one after the other (a plan has a time limit: it is not to share the processor);
    (exit status, summary, CSV text) per seed."""
    found = []
    for i, s in enumerate(seeds):
        csv = folder / f"{i}.csv"
        child = plan_command("--scenario", str(path), "--seed", str(s), "--format", "json", "-o", str(csv))
        out, err = child.communicate(timeout=300)
        assert child.returncode in (0, 1), err
        found.append((child.returncode, json.loads(out), csv.read_text(encoding="utf-8")))
    return found


@pytest.mark.parametrize("path", [BART, DRIVE], ids=["bart", "differential-drive"])
def test_the_examples_are_solved_for_most_seeds_and_every_solution_passes_the_check(tmp_path, path):
    results = plans(path, SEEDS, tmp_path)
    solved = [summary for status, summary, _ in results if summary["solved"]]
    assert len(solved) >= 4, [(s["seed"], s["status"], s["check"]["first_problem"]) for _, s, _ in results]
    for status, summary, csv in results:
        assert status == (0 if summary["solved"] else 1)
        assert summary["seed"] in SEEDS and summary["engine"] == ENGINE
        assert summary["propagations"] > 0 and summary["tree_size"] > 1
        if summary["solved"]:
            check = summary["check"]
            assert summary["exact"] and check["passed"] and check["reaches_goal"]
            assert check["clear_of_obstacles"] and check["constraints_satisfied"]
            assert check["max_deviation"] < 1e-5  # RK4 substeps against an adaptive RK45 at rtol 1e-10
            planner_phase = summary["phases"][0]
            assert planner_phase["name"] == "planner" and planner_phase["time"] <= 1.5 * json_limit(path)
            rows = csv.splitlines()
            assert len(rows) == summary["steps"] + 2  # the header and the start


def json_limit(path) -> float:
    import tomllib

    return tomllib.loads(path.read_text(encoding="utf-8"))["plan"]["time_limit"]


def test_a_seed_repeats_a_plan_in_a_new_process(tmp_path):
    (_, first, csv_a), (_, second, csv_b) = plans(DRIVE, (3, 3), tmp_path)
    assert first["solved"] and second["solved"]
    assert csv_a == csv_b  # the same path to the last digit (the planner stopped at its first solution)
    assert first["propagations"] == second["propagations"] and first["tree_size"] == second["tree_size"]


def test_in_one_process_only_the_first_seed_is_taken(tmp_path):
    path = scenario(tmp_path, DRIVE_TEXT.replace("time_limit = 2", "time_limit = 0.5"))
    plan_scenario(path, seed=11, engine="native")  # the wheel's rule (the cpp engine takes every seed)
    again = plan_scenario(path, seed=12, engine="native")
    assert again.seed is None and "one seed per process" in again.note and "seed 12 is not used" in again.note


def test_native_and_python_propagators_agree():
    problem = bound(BART)
    native, python = StatePropagator(problem, "native"), StatePropagator(problem, "python")
    assert (native.engine, python.engine) == ("native", "python")
    rng = random.Random(7)
    for _ in range(50):
        z = [rng.uniform(-2, 2) for _ in problem.differential]
        u = [rng.uniform(-10, 10) for _ in problem.action_names]
        a, b = native.step(z, u, 0.1), python.step(z, u, 0.1)
        assert max(abs(p - q) for p, q in zip(a, b, strict=True)) < 1e-12
        assert max(abs(p - q) for p, q in zip(native.full(z), python.full(z), strict=True)) < 1e-12
    assert native.count == python.count == 50


@pytest.mark.parametrize("path", [BART, DRIVE], ids=["bart", "differential-drive"])
def test_the_compiled_rules_agree_with_problem_valid(path):
    """The planner's C validity (obstacles, constraints, bounds) and `PlanningProblem.valid`, which the
    independent check uses, judge random configurations alike."""
    problem = bound(path)
    native = StatePropagator(problem, "native")
    rng = random.Random(3)
    verdicts = set()
    for _ in range(2000):
        z = [rng.uniform(low, high) for low, high in problem.state_bounds]
        if path == BART:  # the rear unit near the front one, so that the chassis constraint is sometimes kept
            z[3], z[4] = z[0] - rng.uniform(0.4, 0.6), z[1] + rng.uniform(-0.1, 0.1)
        expected = problem.valid(native.full(z)) is None
        assert native.allowed(z) == expected, z
        verdicts.add(expected)
    assert verdicts == {True, False}


def test_the_python_propagator_plans_too(tmp_path):
    result = plan_scenario(scenario(tmp_path, DRIVE_TEXT), engine="python")
    assert result.engine == "python" and result.solved, result.summary()


def straight(problem, seconds: float) -> tuple[list, list]:
    """Both wheels at 5 rad/s for `seconds`: the controls and the planner-like states."""
    stepper = StatePropagator(problem)
    steps = round(seconds / problem.table.step)
    z = [problem.start[i] for i in problem.differential]
    states = [z]
    for _ in range(steps):
        z = stepper.step(z, [5.0, 5.0], problem.table.step)
        states.append(z)
    return [([5.0, 5.0], steps * problem.table.step)], states


def test_the_check_passes_a_good_plan_and_catches_one_through_an_obstacle(tmp_path):
    clear = bound(scenario(tmp_path, DRIVE_TEXT))
    controls, states = straight(clear, 8.0)  # 0.165 m/s along y = 0.2: from x = 0.2 to 1.52
    verdict = check(clear, controls, states, 4)
    assert verdict.passed and verdict.reaches_goal and verdict.max_deviation < 1e-6
    blocked = bound(scenario(tmp_path, DRIVE_TEXT.replace("circle = [0.9, 0.8, 0.2]", "circle = [0.9, 0.2, 0.05]")))
    verdict = check(blocked, controls, states, 4)
    assert verdict.reaches_goal and not verdict.clear_of_obstacles and not verdict.passed
    assert "plan.obstacles[0]" in verdict.first_problem and verdict.first_problem.startswith("t = ")
    tampered = [([5.0, 4.0], d) for _, d in controls]  # the planner's states no longer match these controls
    verdict = check(clear, tampered, states, 4)
    assert verdict.max_deviation > 0.01 and not verdict.reaches_goal


def test_a_goal_inside_an_obstacle_is_refused_before_planning(tmp_path, monkeypatch):
    from dcml.planning import solve

    monkeypatch.setattr(solve, "solve", lambda *a, **k: pytest.fail("planned"))
    path = scenario(tmp_path, DRIVE_TEXT.replace("circle = [0.9, 0.8, 0.2]", "box = [1.4, 0.1, 1.6, 0.3]"))
    with pytest.raises(
        ScenarioError, match=r"plan.goal: the goal \(x = 1.5, y = 0.2\) lies inside plan.obstacles\[0\]"
    ):
        plan_scenario(path)


def test_stopping_keeps_the_best_path_and_progress_is_heard(tmp_path):
    """A goal behind a wall across the room: no planner reaches it (it solved a merely hard goal
    before the 3,000th poll on a quiet machine now and then), so the plan ends by being stopped."""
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
        return calls[0] > 3000

    result = plan_scenario(  # the wheel polls at every iteration (the cpp engine: test_cpp_engine)
        scenario(tmp_path, hard),
        planner="kpiece",
        should_stop=stop,
        progress=lambda f, m: heard.append(f),
        engine="native",
    )
    assert result.stopped and result.time < 60
    assert len(result.path) > 1 and result.controls  # the best path found so far
    assert result.solved == (result.exact and result.check.passed)
    assert all(0 <= f <= 1 for f in heard)


@pytest.mark.parametrize("name", ["sst", "pdst"])
def test_planners_this_ompl_cannot_construct_are_refused(tmp_path, name):
    from dcml.planning.solve import available_planners

    path = scenario(tmp_path, DRIVE_TEXT.replace("time_limit = 2", "time_limit = 0.5"))
    if name in available_planners():
        assert plan_scenario(path, planner=name, engine="native").planner == name
        return
    with pytest.raises(
        PlanError, match=rf"planner `{name}`: this OMPL build cannot construct .*; choose one of kpiece, rrt, est"
    ):
        plan_scenario(path, planner=name, engine="native")  # the wheel's (the cpp engine has every planner)


def test_the_default_planner_on_the_wheel_is_rrt_which_it_constructs(tmp_path):
    """The default where Syclop (chosen on the planning benchmark, bench/README.md) cannot plan: the
    wheel, which `auto` falls back to without a C++ OMPL, cannot run it; RRT plans there."""
    from dcml.planning.request import DEFAULTS, FALLBACK_PLANNER
    from dcml.planning.solve import available_planners

    assert DEFAULTS["planner"] == "syclop-rrt" and FALLBACK_PLANNER == "rrt" and "rrt" in available_planners()
    path = scenario(tmp_path, DRIVE_TEXT.replace('planner = "rrt"\n', ""))
    assert "planner =" not in path.read_text(encoding="utf-8")
    assert plan_scenario(path, engine="native", seed=1).planner == "rrt"


def test_a_goal_bias_needs_a_planner_with_one_and_a_goal_to_sample(tmp_path):
    from ompl import control as oc

    biased = DRIVE_TEXT.replace('planner = "rrt"', 'planner = "kpiece"\ngoal_bias = 0.2')
    if not hasattr(oc.KPIECE1, "setGoalBias"):  # the scenario chose both: a mistake
        with pytest.raises(PlanError, match="planner `kpiece` takes no goal bias"):
            plan_scenario(scenario(tmp_path, biased), engine="native")  # the wheel's KPIECE1
    bart = BART.read_text(encoding="utf-8").replace('planner = "rrt"', 'planner = "rrt"\ngoal_bias = 0.2')
    (tmp_path / "bart.toml").write_text(
        bart.replace('file = "', f'file = "{BART.parent.as_posix()}/'), encoding="utf-8"
    )
    for engine in ("native", "auto"):
        with pytest.raises(PlanError, match="goal_bias needs a goal OMPL can sample"):
            plan_scenario(tmp_path / "bart.toml", engine=engine)


def test_the_result_as_data(tmp_path):
    result = plan_scenario(scenario(tmp_path, DRIVE_TEXT))
    summary = result.summary()
    json.dumps(summary)  # plain data
    assert summary["solved"] is result.solved and summary["steps"] == len(result.path) - 1
    assert sum(c["duration"] for c in summary["controls"]) == pytest.approx(result.times[-1])
    header, first, *_ = result.csv_text().splitlines()
    assert header == "t,x,y,theta,u_l,u_r"
    assert [float(v) for v in first.split(",")[:4]] == [0.0, 0.2, 0.2, 0.0]
    assert result["x"][0] == 0.2 and len(result["t"]) == len(result.path)
    assert math.isfinite(result.path_length) and result.path_length >= 1.3 - 0.2  # at least start to goal region
    assert result.check.compared == ("x", "y", "theta") and summary["check"]["compared"] == ["x", "y", "theta"]
    result.plot(tmp_path / "plan.svg")
    assert (tmp_path / "plan.svg").read_text(encoding="utf-8").lstrip().startswith("<?xml")


def test_a_planner_chosen_by_the_caller_without_a_goal_bias_leaves_it_unused(tmp_path):
    from ompl import control as oc

    if hasattr(oc.KPIECE1, "setGoalBias"):
        pytest.skip("this OMPL's KPIECE1 takes a goal bias")
    biased = DRIVE_TEXT.replace('planner = "rrt"', 'planner = "rrt"\ngoal_bias = 0.2').replace(
        "time_limit = 2", "time_limit = 0.5"
    )
    result = plan_scenario(scenario(tmp_path, biased), planner="kpiece", engine="native")
    assert result.planner == "kpiece" and "plan.goal_bias is not used" in result.note


@pytest.mark.parametrize("name", ["rrt", "kpiece", "est"])
def test_the_planners_this_ompl_has_plan(tmp_path, name):
    path = scenario(tmp_path, DRIVE_TEXT.replace("time_limit = 2", "time_limit = 0.5"))
    result = plan_scenario(path, planner=name)
    assert result.planner == name and result.propagations > 0 and result.tree_size > 1
    assert result.solved == (result.exact and result.check.passed)


def test_an_unreadable_scenario_is_a_scenario_error(tmp_path):
    with pytest.raises(ScenarioError, match=r"none\.toml: cannot read it"):
        plan_scenario(tmp_path / "none.toml")


LEAKS = """
import gc, sys
from dcml.jobs import plan_scenario
for _ in range(3):
    plan_scenario(sys.argv[1], time_limit=0.3, seed=1)
gc.collect()
kept = [o for o in gc.get_objects() if type(o).__module__.startswith("ompl")]
print(sum(1 for o in kept if type(o).__name__ == "SpaceInformation"))
"""


@pytest.mark.parametrize("path", [DRIVE, BART], ids=["drive", "bart"])
def test_a_plan_leaves_nothing_of_ompl_behind(path):
    """Every plan's OMPL objects (its tree of states among them) go when the plan is done: nothing
    of OMPL is kept alive by a reference cycle through C++, and OMPL's bindings report no leak as
    the process ends."""
    import subprocess
    import sys
    from pathlib import Path

    server = Path(__file__).resolve().parents[2] / "server"
    done = subprocess.run(
        [sys.executable, "-c", LEAKS, str(path)],
        capture_output=True,
        text=True,
        timeout=300,
        env={**__import__("os").environ, "PYTHONPATH": str(server)},
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["0"]
    assert "leaked" not in done.stderr, done.stderr[:2000]


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"seed": -5}, "the seed must be a whole number from 0 to 2147483647, not -5"),
        ({"seed": "1"}, "the seed must be a whole number"),
        ({"seed": 2**40}, "the seed must be a whole number"),
        ({"seed": True}, "the seed must be a whole number"),
        ({"time_limit": "1"}, "the time limit must be a number of seconds > 0, not '1'"),
        ({"time_limit": [1]}, "the time limit must be a number"),
        ({"model_name": 3}, "model_name must be a model's name"),
    ],
)
def test_options_of_the_wrong_kind_are_plan_errors(options, message):
    with pytest.raises(PlanError, match=message):
        plan_scenario(DRIVE, **options)


@pytest.mark.parametrize("path", [None, 3, b"drive.toml"])
def test_a_scenario_path_of_the_wrong_kind_is_a_plan_error(path):
    with pytest.raises(PlanError, match="scenario_path must be the path of a scenario file"):
        plan_scenario(path)


RING = """BEGIN Ring
ACTION : v in [-1, 1], w in [-1, 1];
CONFIG : x periodic, y, theta periodic;
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = w;
END;
"""

RING_PLAN = """
[model]
file = "ring.dcml"

[initial]
x = 3.0
y = 0.5
theta = 0

[plan]
time_limit = 1

[plan.goal]
x = -3.0
y = 0.5
tolerance = 0.1

[plan.bounds]
y = [0, 1]
"""


def test_path_length_does_not_count_the_seam_of_a_periodic_plane_coordinate(tmp_path):
    """x wraps into [-pi, pi) (a robot on a cylinder): a step from 3.1 to -3.1 is 0.083 long, not 6.2."""
    from dcml.planning.run import _length

    (tmp_path / "ring.dcml").write_text(RING, encoding="utf-8")
    (tmp_path / "ring.toml").write_text(RING_PLAN, encoding="utf-8")
    problem = bound(tmp_path / "ring.toml")
    path = [[3.0, 0.5, 0.0], [3.1, 0.5, 0.0], [-3.1, 0.5, 0.0], [-3.0, 0.6, 0.0]]
    seam = 2 * math.pi - 6.2
    assert _length(problem, path) == pytest.approx(0.1 + seam + math.hypot(0.1, 0.1), abs=1e-12)
    assert problem.difference(0, 3.1, -3.1) == pytest.approx(seam)  # the check's deviation takes it too


def test_the_check_compares_every_configuration_algebraic_ones_too():
    """BART's x, y, theta are algebraic: the planner's values of them are compared too, and the
    check says which configurations its largest deviation covers."""
    problem = bound(BART)
    stepper = StatePropagator(problem)
    z = [problem.start[i] for i in problem.differential]
    controls = [([0.0] * len(problem.action_names), 1.0)]
    states = [z] * (round(1.0 / problem.table.step) + 1)
    exact = check(problem, controls, states, 4, full=stepper.full)
    assert exact.compared == problem.config_names and exact.max_deviation < 1e-9
    assert exact.summary()["compared"] == list(problem.config_names)
    x = problem.config_names.index("x")
    assert x not in problem.differential

    def drifted(state):  # the planner's algebraic x off by 0.3, its differential states exact
        y = stepper.full(state)
        y[x] += 0.3
        return y

    assert check(problem, controls, states, 4, full=drifted).max_deviation == pytest.approx(0.3, abs=1e-6)
    alone = check(problem, controls, states, 4)
    assert alone.compared == tuple(problem.config_names[i] for i in problem.differential)


def test_planning_plans_a_bound_problem_and_reads_no_file(tmp_path):
    """`dcml.planning.plan` takes a problem already bound (the jobs layer reads and binds the
    scenario): with the scenario and the model files gone, it still plans; and its module imports
    no scenario reader."""
    import ast
    from pathlib import Path

    from dcml import planning

    path = scenario(tmp_path, DRIVE_TEXT)
    s, problem = bind(path)
    for file in tmp_path.iterdir():
        file.unlink()
    result = planning.plan(problem, figure=s.plot, time_limit=0.5, engine="python")
    assert result.model_name == problem.model.name and result.path[0] == list(problem.start)
    assert result.propagations > 0 and result.drawing["title"] == s.plot.title
    source = Path(planning.run.__file__).read_text(encoding="utf-8")
    names = {n.module for n in ast.walk(ast.parse(source)) if isinstance(n, ast.ImportFrom)}
    assert not {m for m in names if m and "scenario" in m}, names


def test_the_plot_draws_a_big_tree_evenly_thinned(tmp_path, monkeypatch):
    """A tree of 175,673 states (the C++ engine in 10 s) took 19 s to draw after a Ctrl-C: at most
    MAX_TREE_EDGES of its edges are drawn, taken evenly."""
    from dcml.planning import run

    monkeypatch.setattr(run, "MAX_TREE_EDGES", 10)
    result = plan_scenario(scenario(tmp_path, DRIVE_TEXT.replace("time_limit = 2", "time_limit = 0.5")), seed=5)
    assert result.tree_size > 40
    assert 5 <= len(result.drawing["tree"]) <= 10
