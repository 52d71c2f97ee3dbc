"""Hostile numbers in a `[plan]` table: every one bounded before OMPL is touched, each mistake one
line naming its key (issue 20, items 7 to 9), never a hang, an overflow or OMPL's RuntimeError."""

from __future__ import annotations

import pytest
from dcml.jobs.plan import load
from dcml.planning.independent_check import check
from dcml.scenario import ScenarioError
from dcml.scenario import plan_binding as problems
from dcml.scenario.plan_table import MAX_CONSTRAINTS, MAX_CORNERS, MAX_OBSTACLES
from dcml.simulation.inputs import MAX_OUTPUTS

from .helpers import DRIVE_TEXT, dcml_plan, require_ompl, scenario


def _error(tmp_path, text: str) -> ScenarioError:
    path = scenario(tmp_path, text)
    with pytest.raises(ScenarioError) as caught:
        s, model = load(path)
        problems.bind_plan(s, model)
    assert "\n" not in caught.value.message and caught.value.fix
    return caught.value


def _edit(old: str, new: str) -> str:
    assert old in DRIVE_TEXT
    return DRIVE_TEXT.replace(old, new, 1)


CIRCLES = "".join(f"\n[[plan.obstacles]]\ncircle = [{5 + i * 0.001}, 5, 0.0001]\n" for i in range(MAX_OBSTACLES))
ONE_MORE = "\n[[plan.obstacles]]\ncircle = [4, 4, 0.1]\n"
CASES = [
    # (old, new): the key named, a part of the message
    (("time_limit = 2", "time_limit = 2\nstep = 1e-300"), "plan.step", "1e-300 s is outside [1e-06, 1000] s"),
    (("time_limit = 2", "time_limit = 2\nstep = 1e6"), "plan.step", "is outside [1e-06, 1000] s"),
    (("time_limit = 2", "time_limit = 1e300"), "plan.time_limit", "longer than a day"),
    (("robot_radius = 0.1", "robot_radius = 1e308"), "plan.robot_radius", "1e+308 is out of range"),
    (("x = [0, 2]", "x = [-1e308, 1e308]"), "plan.bounds.x[0]", "-1e+308 is out of range"),
    (("y = [0, 1]", "y = [0, 1e10]"), "plan.bounds.y[1]", "within ±1e+09"),
    (("tolerance = 0.2", "tolerance = 1e308"), "plan.goal.tolerance", "1e+308 is out of range"),
    (("tolerance = 0.2", "tolerance = 5"), "plan.goal.tolerance", "not smaller than the planning region"),
    (("tolerance = 0.2", "tolerance = 0.2\nheading_tolerance = 7"), "plan.goal.heading_tolerance", "more than π"),
    (("x = 1.5\n", "x = 1e300\n"), "plan.goal.x", "out of range"),
    (("x = 1.5\ny = 0.2\ntolerance = 0.2", "theta = 1\ntolerance = 1e9"), "plan.goal.tolerance", "angles only (theta)"),
    (("circle = [0.9, 0.8, 0.2]", "circle = [1e200, 0.8, 0.2]"), "plan.obstacles[0].circle[0]", "out of range"),
    (("circle = [0.9, 0.8, 0.2]", "polygon = [[0, 0], [1, 0], [0, 1e200]]"), "plan.obstacles[0].polygon[2]", "range"),
    (("[plan.bounds]", "[plan.actions]\nu_l = [-1e300, 1]\n\n[plan.bounds]"), "plan.actions.u_l[0]", "out of range"),
    (
        ("[[plan.obstacles]]\ncircle = [0.9, 0.8, 0.2]", CIRCLES + ONE_MORE),
        "plan.obstacles",
        f"{MAX_OBSTACLES + 1:,} obstacles",
    ),
]


@pytest.mark.parametrize(("edit", "key", "part"), CASES, ids=[c[1] + ":" + c[2][:20] for c in CASES])
def test_each_number_out_of_range_is_named_before_planning(tmp_path, edit, key, part):
    error = _error(tmp_path, _edit(*edit))
    assert error.key == key, error.message
    assert part in error.message, error.message


def test_too_many_constraints_are_refused(tmp_path):
    constraint = '\n[[plan.constraints]]\nexpr = "x + y"\nmax = 100\n'
    error = _error(tmp_path, DRIVE_TEXT + constraint * (MAX_CONSTRAINTS + 1))
    assert error.key == "plan.constraints" and f"{MAX_CONSTRAINTS + 1:,} constraints are more than" in error.message


def test_the_obstacle_limit_itself_is_accepted(tmp_path):
    path = scenario(tmp_path, _edit("[[plan.obstacles]]\ncircle = [0.9, 0.8, 0.2]", CIRCLES))
    s, model = load(path)
    assert len(problems.bind_plan(s, model).table.obstacles) == MAX_OBSTACLES


def test_polygons_of_too_many_corners_altogether_are_refused(tmp_path):
    corners = ", ".join(f"[{5 + k * 1e-4}, {5 + (k % 2) * 1e-4}]" for k in range(MAX_CORNERS // 2 + 1))
    polygons = f"\n[[plan.obstacles]]\npolygon = [{corners}]\n" * 2
    error = _error(tmp_path, _edit("[[plan.obstacles]]\ncircle = [0.9, 0.8, 0.2]", polygons))
    assert error.key == "plan.obstacles[1].polygon" and f"more than {MAX_CORNERS:,} corners" in error.message


def test_limits_taken_from_the_model_are_bounded_too(tmp_path):
    model = tmp_path / "wide.dcml"
    model.write_text(
        "BEGIN Wide\nACTION : v in [-1, 1], w in [-1, 1];\n"
        "CONFIG : x in [-1e300, 1e300], y in [0, 2], theta periodic;\n"
        "d(x) = v * cos(theta);\nd(y) = v * sin(theta);\nd(theta) = w;\nEND;\n",
        encoding="utf-8",
    )
    text = DRIVE_TEXT.replace('file = "differential-drive.dcml"', f'file = "{model}"').replace("x = [0, 2]\n", "")
    (tmp_path / "s.toml").write_text(text, encoding="utf-8")
    s, m = load(tmp_path / "s.toml")
    with pytest.raises(ScenarioError) as caught:
        problems.bind_plan(s, m)
    assert caught.value.key == "plan.bounds.x" and "in Wide reach beyond ±1e+09" in caught.value.message
    assert "[plan.bounds] x = [-1, 5]" in caught.value.fix


def test_a_plan_too_long_to_check_is_said_so_without_building_its_outputs(tmp_path):
    s, model = load(scenario(tmp_path, _edit("time_limit = 2", "time_limit = 2\nstep = 1000")))
    problem = problems.bind_plan(s, model)
    steps = MAX_OUTPUTS // 4 + 1  # 4 points a step
    verdict = check(problem, [([0.0, 0.0], steps * 1000.0)], [list(problem.start[:3])], 4)
    assert not verdict.passed and verdict.first_problem.startswith("the plan was not checked: its ")


@pytest.mark.parametrize(
    ("edit", "part"),
    [
        (("time_limit = 2", "time_limit = 2\nstep = 1e-300"), "plan.step: 1e-300 s is outside"),
        (("robot_radius = 0.1", "robot_radius = 1e308"), "plan.robot_radius: 1e+308 is out of range"),
        (("x = [0, 2]", "x = [-1e308, 1e308]"), "plan.bounds.x[0]: -1e+308 is out of range"),
        (("tolerance = 0.2", "tolerance = 1e308"), "plan.goal.tolerance: 1e+308 is out of range"),
    ],
)
def test_the_cli_says_one_line_where_it_hung_overflowed_or_raised(tmp_path, edit, part):
    """Before: step 1e-300 ran 14 minutes (OMPL took a step of its own, the check counted 1e302
    steps), robot_radius 1e308 an OverflowError, bounds of ±1e308 OMPL's RuntimeError, tolerance
    1e308 "reaches the goal: yes … ends 4.46e+306 from the goal"."""
    require_ompl()
    result = dcml_plan("--scenario", str(scenario(tmp_path, _edit(*edit))), "-o", str(tmp_path / "p.csv"))
    assert result.returncode == 1, result.stdout
    (line,) = result.stderr.splitlines()
    assert line.startswith("dcml plan: error: ") and part in line
    assert not (tmp_path / "p.csv").exists()


def test_a_time_limit_beyond_a_day_is_a_usage_error(tmp_path):
    result = dcml_plan("--scenario", str(scenario(tmp_path, DRIVE_TEXT)), "--time", "1e300")
    assert result.returncode == 2 and "at most a day" in result.stderr


def test_a_constraint_of_1200_summed_terms_plans(tmp_path):
    require_ompl()
    terms = " + ".join(["0.0001 * x"] * 1200)
    text = DRIVE_TEXT + f'\n[[plan.constraints]]\nexpr = "{terms}"\nmax = 100\n'
    result = dcml_plan("--scenario", str(scenario(tmp_path, text)), "--time", "1")
    assert "Traceback" not in result.stderr and "RecursionError" not in result.stderr
    assert result.returncode in (0, 1) and "check (simulated again)" in result.stdout, result.stderr


def test_a_state_far_beyond_the_bounds_is_judged_without_overflow(tmp_path):
    """The check judges the simulated motion, which may blow up: (1e200 - cx) ** 2 raised OverflowError."""
    s, model = load(scenario(tmp_path, DRIVE_TEXT))
    problem = problems.bind_plan(s, model)
    far = [1e200, 1e200, 0.0]
    assert problem.collision(far) is None
    assert problem.goal_distance(far) == float("inf") and not problem.reaches(far)
