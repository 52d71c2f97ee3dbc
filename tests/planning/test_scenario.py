"""The `[plan]` table: every key read and checked, and every mistake one line naming the file, the
dotted key and the fix — found before OMPL is touched (the goal inside an obstacle among them)."""

from __future__ import annotations

import math

import pytest
from dcml.jobs.plan import load
from dcml.planning.request import DEFAULTS, PlanRequest
from dcml.scenario import ScenarioError
from dcml.scenario import plan_binding as problems

from .helpers import DRIVE_TEXT, EXAMPLES, scenario


def bound(tmp_path, text: str):
    path = scenario(tmp_path, text)
    s, model = load(path)
    return s, problems.bind_plan(s, model)


def test_the_table_is_read_with_defaults(tmp_path):
    s, problem = bound(tmp_path, DRIVE_TEXT)
    table = s.tables["plan"]
    assert isinstance(table, PlanRequest)
    assert table.planner == "rrt" and table.time_limit == 2 and table.step == DEFAULTS["step"]
    assert table.control_duration == DEFAULTS["control_duration"] and table.seed is None
    assert table.goal == {"x": 1.5, "y": 0.2} and table.tolerance == 0.2
    assert problem.state_bounds == ((0, 2), (0, 1), (-math.pi, math.pi))  # theta: periodic, the model's range
    assert problem.control_bounds == ((-6.7, 6.7), (-6.7, 6.7))  # the model's limits
    assert problem.points == ((0, 1),)  # x, y
    assert problem.start == (0.2, 0.2, 0.0)


def test_every_key_of_the_bart_example_is_bound():
    s, model = load(EXAMPLES / "bart-plan.toml")
    problem = problems.bind_plan(s, model)
    names = problem.config_names
    assert [names[i] for i in problem.differential] == [
        "x_front",
        "y_front",
        "phi_front",
        "x_rear",
        "y_rear",
        "phi_rear",
    ]
    assert problem.start[names.index("theta")] == pytest.approx(math.pi / 4)  # algebraic, computed
    assert [(names[a], names[b]) for a, b in problem.points] == [("x_front", "y_front"), ("x_rear", "y_rear")]
    assert problem.goal == ((names.index("x"), 5.6), (names.index("y"), 0.0))  # algebraic configurations
    ((_, value),) = problem.constraints
    assert value(list(problem.start)) == pytest.approx(0.5)  # the chassis length at the start
    assert problem.valid(list(problem.start)) is None
    stretched = list(problem.start)
    stretched[names.index("x_front")] = 0.4  # the units 0.65 m apart: more than 10 % over
    assert "plan.constraints[0]" in problem.valid(stretched)


def test_obstacles_and_the_clearance_decide_validity(tmp_path):
    _, problem = bound(tmp_path, DRIVE_TEXT)
    assert problem.valid([0.9, 0.8, 0.0]) == "(x, y) touches plan.obstacles[0]"
    assert problem.valid([0.9, 0.55, 0.0]) is not None  # 0.25 from the centre: within radius 0.2 + clearance 0.1
    assert problem.valid([0.9, 0.45, 0.0]) is None  # 0.35 away
    assert problem.reaches([1.6, 0.3, 2.0]) and not problem.reaches([1.8, 0.2, 0.0])


P = "[plan]\nplanner"
GOAL = "[plan.goal]\n"
BOUNDS = "[plan.bounds]\n"
OBST = "[[plan.obstacles]]\ncircle = [0.9, 0.8, 0.2]"
CASES = [
    # (replace this, with that, …), the key named, a part of the message
    ((P, "[plan]\nplannr = 1\nplanner"), "plan.plannr", "unknown key in [plan]; did you mean `planner`?"),
    (('planner = "rrt"', 'planner = "rtt"'), "plan.planner", "unknown value `rtt`"),
    (("time_limit = 2", "time_limit = -1"), "plan.time_limit", "must be greater than 0"),
    ((P, '[plan]\nstep = "a"\nplanner'), "plan.step", "must be a number"),
    ((P, "[plan]\ncontrol_duration = [5, 2]\nplanner"), "plan.control_duration", "the minimum 5 is larger"),
    ((P, "[plan]\ncontrol_duration = [0, 2]\nplanner"), "plan.control_duration[0]", "between 1 and"),
    ((P, "[plan]\ncontrol_duration = 3\nplanner"), "plan.control_duration", "must be an array"),
    ((P, "[plan]\ngoal_bias = 2\nplanner"), "plan.goal_bias", "must lie in [0, 1]"),
    ((P, "[plan]\nseed = -1\nplanner"), "plan.seed", "must be between 0 and"),
    ((P, "[plan]\nseed = 1.5\nplanner"), "plan.seed", "must be an integer"),
    (("robot_radius = 0.1", "robot_radius = -0.1"), "plan.robot_radius", "must be 0 or more"),
    ((P, '[plan]\nrobot_points = [["x"]]\nplanner'), "plan.robot_points[0]", "pair of configuration names"),
    ((P, '[plan]\nrobot_points = [["x", "yy"]]\nplanner'), "plan.robot_points[0]", "unknown configuration `yy`"),
    (("tolerance = 0.2", "tolerance = 0"), "plan.goal.tolerance", "must be greater than 0"),
    (("x = 1.5\ny = 0.2\ntolerance", "tolerance"), "plan.goal", "names no configuration"),
    ((GOAL, GOAL + "xx = 1\n"), "plan.goal.xx", "unknown configuration `xx` of DifferentialDrive"),
    ((GOAL, GOAL + "u_l = 1\n"), "plan.goal.u_l", "unknown configuration `u_l`"),
    ((GOAL, GOAL + 'y = "a"\n'), "plan.goal", "not valid TOML"),  # a key given twice
    (("x = 1.5\n", 'x = "far"\n'), "plan.goal.x", "must be a number"),
    (("x = [0, 2]", "x = [2, 1]"), "plan.bounds.x", "the low end 2 is not below the high end 1"),
    (("x = [0, 2]", "x = [1]"), "plan.bounds.x", "needs two numbers"),
    (("x = [0, 2]", "x = [0, inf]"), "plan.bounds.x[1]", "must be a finite number"),
    ((BOUNDS, BOUNDS + "thetta = [0, 1]\n"), "plan.bounds.thetta", "did you mean `theta`?"),
    (("x = [0, 2]\n", ""), "plan.bounds.x", "`x` has no limits in DifferentialDrive, and a planner"),
    (("x = [0, 2]", "x = [0.5, 2]"), "initial.x", "outside the planning bounds [0.5, 2]"),
    (("x = 1.5\n", "x = 2.5\n"), "plan.goal.x", "outside the planning bounds [0, 2]"),
    ((BOUNDS, "[plan.actions]\nu_ll = [-1, 1]\n" + BOUNDS), "plan.actions.u_ll", "did you mean `u_l`?"),
    ((BOUNDS, "[plan.actions]\nu_l = [-10, 10]\n" + BOUNDS), "plan.actions.u_l", "outside `u_l`'s limits"),
    ((OBST, "[[plan.obstacles]]\ncircle = [0.9, 0.8, 0]"), "plan.obstacles[0].circle", "the radius must be"),
    ((OBST, "[[plan.obstacles]]\ncircle = [0.9, 0.8]"), "plan.obstacles[0].circle", "needs 3 numbers"),
    ((OBST, OBST + "\nbox = [0, 0, 1, 1]"), "plan.obstacles[0]", "exactly one shape"),
    ((OBST, "[[plan.obstacles]]\nsphere = [1, 1, 1]"), "plan.obstacles[0].sphere", "unknown key"),
    ((OBST, "[[plan.obstacles]]\nbox = [1, 1, 0, 0]"), "plan.obstacles[0].box", "below and left"),
    ((OBST, "[[plan.obstacles]]\npolygon = [[0, 0], [1, 1]]"), "plan.obstacles[0].polygon", "at least 3 corners"),
    ((OBST, "[[plan.obstacles]]\npolygon = [[0, 0], [1], [1, 1]]"), "plan.obstacles[0].polygon[1]", "a corner"),
    ((OBST, "", "robot_radius = 0.1", 'robot_radius = 0.1\nobstacles = "a"'), "plan.obstacles", "must be an array"),
    ((OBST, OBST + '\n[[plan.constraints]]\nexpr = "x + y"'), "plan.constraints[0]", "neither min nor max"),
    ((OBST, OBST + "\n[[plan.constraints]]\nmin = 1"), "plan.constraints[0].expr", "missing"),
    ((OBST, OBST + '\n[[plan.constraints]]\nexpr = "x +"\nmax = 1'), "plan.constraints[0].expr", "not a DCML"),
    ((OBST, OBST + '\n[[plan.constraints]]\nexpr = "x + yy"\nmax = 1'), "plan.constraints[0].expr", "`yy`"),
    ((OBST, OBST + '\n[[plan.constraints]]\nexpr = "x"\nmin = 2\nmax = 1'), "plan.constraints[0]", "not below max"),
    ((OBST, "[[plan.obstacles]]\ncircle = [1.5, 0.2, 0.1]"), "plan.goal", "lies inside plan.obstacles[0]"),
    ((OBST, "[[plan.obstacles]]\ncircle = [1.5, 0.35, 0.1]"), "plan.goal", "within the robot's radius 0.1"),
    ((OBST, "[[plan.obstacles]]\nbox = [0, 0, 0.3, 0.3]"), "initial", "the start is not allowed"),
]


@pytest.mark.parametrize(("edit", "key", "part"), CASES, ids=[f"{c[1]}:{c[2][:24]}" for c in CASES])
def test_each_mistake_names_the_file_the_key_and_a_fix(tmp_path, edit, key, part):
    text = DRIVE_TEXT
    for old, new in zip(edit[::2], edit[1::2], strict=True):
        assert old in text
        text = text.replace(old, new, 1)
    with pytest.raises(ScenarioError) as caught:
        bound(tmp_path, text)
    error = caught.value
    assert error.where.endswith("s.toml"), error.message
    if error.key is not None:  # invalid TOML has a line and column instead of a key
        assert error.key == key, error.message
    assert part in error.message, error.message
    assert error.fix, f"no fix offered: {error.message}"
    assert "\n" not in error.message


def test_a_scenario_without_a_plan_table_or_goal(tmp_path):
    head = DRIVE_TEXT.split("[plan]")[0]
    with pytest.raises(ScenarioError, match=r"plan: missing: planning needs a \[plan\] table"):
        bound(tmp_path, head)
    with pytest.raises(ScenarioError, match=r"plan.goal: missing"):
        bound(tmp_path, head + "[plan]\nplanner = 'rrt'\n")


def test_an_action_without_limits_anywhere_is_named(tmp_path):
    (tmp_path / "free.dcml").write_text(
        "BEGIN Free\nACTION : v in [-1, 1], w;\nCONFIG : x, y, theta periodic;\n"
        "d(x) = v * cos(theta);\nd(y) = v * sin(theta);\nd(theta) = w;\nEND;\n",
        encoding="utf-8",
    )
    text = DRIVE_TEXT.replace('file = "differential-drive.dcml"', 'file = "free.dcml"')
    (tmp_path / "s.toml").write_text(text, encoding="utf-8")
    s, model = load(tmp_path / "s.toml")
    with pytest.raises(ScenarioError) as caught:
        problems.bind_plan(s, model)
    assert caught.value.key == "plan.actions.w"
    assert "the action `w` has no limits in Free" in caught.value.message
    assert "[plan.actions] w = [-1, 1]" in caught.value.message
    fixed = text.replace("[plan.bounds]", "[plan.actions]\nw = [-2, 2]\n\n[plan.bounds]")
    (tmp_path / "s.toml").write_text(fixed, encoding="utf-8")
    s, model = load(tmp_path / "s.toml")
    assert problems.bind_plan(s, model).control_bounds == ((-1, 1), (-2, 2))


def test_other_commands_accept_the_plan_table():
    """`dcml simulate` reads a scenario with a [plan] table (registered in EXTENSIONS) and ignores it."""
    from dcml import scenario as scenarios
    from dcml.scenario import plan_table

    assert scenarios.EXTENSIONS["plan"] is plan_table.read
    s = scenarios.read(EXAMPLES / "bart-plan.toml")
    assert s.tables["plan"].planner in ("rrt", "kpiece")


def test_the_documented_example_is_a_valid_scenario(tmp_path):
    """docs/scenarios.md's [plan] example binds against BART as written."""
    text = (EXAMPLES.parent / "docs" / "scenarios.md").read_text(encoding="utf-8")
    section = text[text.index("## Planning: the `[plan]` table") :]
    example = section[section.index("```toml\n") + len("```toml\n") : section.index("```\n", section.index("```toml"))]
    _, problem = bound(tmp_path, example)
    assert problem.table.planner == "rrt" and len(problem.table.obstacles) == 3 and len(problem.constraints) == 1


def test_the_bart_example_says_what_it_holds_and_how_make_demo_runs_it():
    """bart-plan.toml's comments said "within 0.25 m" of a goal with tolerance 0.35 and a command
    other than `make demo`'s: the numbers its comments state are its values, and its command is the
    Makefile's (and the README's)."""
    import re
    import tomllib

    path = EXAMPLES / "bart-plan.toml"
    text = path.read_text(encoding="utf-8")
    plan = tomllib.loads(text)["plan"]

    def comment(key: str) -> str:
        (found,) = re.findall(rf"^{re.escape(key)}(?:\s*=[^#\n]*)?\s*#\s*(.*)$", text, re.M)
        return found

    assert f"within {plan['goal']['tolerance']:g} m" in comment("[plan.goal]")
    shortest, longest = (n * plan["step"] for n in plan["control_duration"])
    assert f"holds {shortest:g} s to {longest:g} s" in comment("control_duration")
    (constraint,) = plan["constraints"]
    nominal, share = (
        float(x) for x in re.findall(r"([\d.]+) m nominal, within (\d+) %", comment("[[plan.constraints]]"))[0]
    )
    assert (constraint["min"], constraint["max"]) == pytest.approx(
        (nominal * (1 - share / 100), nominal * (1 + share / 100))
    )
    (command,) = re.findall(r"^# Plan it \(as `make demo` does\): (.*)$", text, re.M)
    makefile = (EXAMPLES.parent / "Makefile").read_text(encoding="utf-8")
    assert f"\t$(VENV)/bin/{command}\n" in makefile
    assert f"\n{command}\n" in (EXAMPLES.parent / "README.md").read_text(encoding="utf-8")


def test_the_goal_check_judges_only_the_obstacles_near_the_goal(tmp_path, monkeypatch):
    """20,000 circles away from the goal and one over it, last: the scenario is refused naming that
    one, and the check measured the distance to a few obstacles (the index's), not to each of them."""
    circles = "".join(
        f"[[plan.obstacles]]\ncircle = [{2 * (k % 200 + 0.5) / 200:.5f}, {0.6 + 0.4 * (k // 200) / 100:.5f}, 0.001]\n"
        for k in range(20_000)
    )
    text = DRIVE_TEXT.replace("[[plan.obstacles]]\n", circles + "[[plan.obstacles]]\ncircle = [1.5, 0.2, 0.05]\n#", 1)
    s, model = load(scenario(tmp_path, text))
    measured = []
    distance = problems.geometry.distance
    monkeypatch.setattr(problems.geometry, "distance", lambda *a: measured.append(a) or distance(*a))
    with pytest.raises(
        ScenarioError, match=r"plan.goal: the goal \(x = 1.5, y = 0.2\) lies inside plan.obstacles\[20000\]"
    ):
        problems.bind_plan(s, model)
    assert 0 < len(measured) < 50, len(measured)
