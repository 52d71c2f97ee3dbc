"""The planner's state space and goal (issue 22, item 2): periodic configurations as SO(2), distance
weights per configuration, and goals per configuration with tolerances of their own — read, bound,
judged by `PlanningProblem.goal_distance`, and planned (seeded plans that pass the independent check)."""

from __future__ import annotations

import csv
import itertools
import json
import math

import pytest
from dcml.jobs.plan import load
from dcml.scenario import ScenarioError
from dcml.scenario import plan_binding as problems

from .helpers import BART, DRIVE_TEXT, EXAMPLES, bound, plan_command, require_ompl, scenario

#: A second-order unicycle: the actions are accelerations, so a plan that ends at rest must slow down.
UNICYCLE2 = """
/** A second-order unicycle: accelerations drive the forward speed and the turn rate. */
BEGIN Unicycle2
ACTION : a in [-0.25, 0.25], alpha in [-0.25, 0.25];
CONFIG : x, y, theta periodic, v in [-0.5, 0.5], w in [-0.5, 0.5];
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = w;
d(v) = a;
d(w) = alpha;
END;
"""

REST = """
[model]
file = "unicycle2.dcml"

[initial]
x = 0
y = 0
theta = 0
v = 0
w = 0

[plan]
planner = "rrt"
time_limit = 60
goal_bias = 0.1
control_duration = [1, 20]

[plan.goal]            # a full state: there, heading east, at rest
x = 1
y = 0
theta = 0
tolerance = 0.2
heading_tolerance = 0.3
v = { value = 0, tolerance = 0.05 }
w = { value = 0, tolerance = 0.05 }

[plan.bounds]
x = [-0.5, 1.5]
y = [-0.5, 0.5]
"""

#: A unicycle facing west (θ = 3) that must end facing west the other side of the seam (θ = -3),
#: its heading kept near west: it turns across θ = ±π.
CROSSING = """
[model]
file = "unicycle.dcml"

[initial]
x = 0
y = 0
theta = 3

[plan]
planner = "rrt"
time_limit = 30
goal_bias = 0.1

[plan.goal]
x = -1
y = 0
theta = -3
tolerance = 0.1
heading_tolerance = 0.1

[plan.bounds]
x = [-2, 1]
y = [-1, 1]

[[plan.constraints]]
expr = "cos(theta)"
max = -0.9
"""


def rest_problem(tmp_path, text: str = REST):
    (tmp_path / "unicycle2.dcml").write_text(UNICYCLE2, encoding="utf-8")
    path = tmp_path / "rest.toml"
    path.write_text(text, encoding="utf-8")
    return path


def distance(problem, a: list[float], b: list[float]) -> float:
    """The planner's distance between two differential configurations, through OMPL's state space."""
    require_ompl()
    from dcml.planning import solve

    ob, _, _ = solve.ompl()
    space, layout = solve.state_space(ob, problem)
    _, write = solve.access(space, layout)
    first, second = space.allocState(), space.allocState()
    write(first, a)
    write(second, b)
    return space.distance(first, second)


def test_a_periodic_configuration_is_a_circle_in_the_planners_distance(tmp_path):
    """θ = 3.1 and -3.1 are 2π - 6.2 = 0.083 apart (the real line of OMPL's old state space put them 6.2 apart)."""
    problem = bound(scenario(tmp_path, DRIVE_TEXT + "\n[plan.weights]\ntheta = 1\n"))
    assert problem.circular == (False, False, True)
    assert distance(problem, [1, 0.5, 3.1], [1, 0.5, -3.1]) == pytest.approx(2 * math.pi - 6.2)
    assert distance(problem, [1, 0.5, 3.1], [1, 0.5, 3.0]) == pytest.approx(0.1)
    # a periodic configuration bounded narrower than its period is an interval
    narrow = bound(scenario(tmp_path, DRIVE_TEXT.replace("[plan.bounds]", "[plan.bounds]\ntheta = [-1, 1]")))
    assert narrow.circular == (False, False, False)


def test_distance_weights_default_from_the_models_rates_and_can_be_given(tmp_path):
    problem = bound(scenario(tmp_path, DRIVE_TEXT))  # x in [0, 2], y in [0, 1], theta periodic
    # the top rates: r/2 (u_l + u_r) and r/L (u_r - u_l) at the wheels' limits of ±6.7
    v_max, turn = 0.033 / 2 * 13.4, 0.033 / 0.16 * 13.4
    assert problem.top_rates == pytest.approx((v_max, v_max, turn), rel=1e-3)
    # the plane's coordinates weigh 1; theta the distance driven while it turns: v_max / ω_max = L / 2
    assert problem.distance_weights == pytest.approx((1.0, 1.0, 0.08), rel=1e-3)
    # the intervals weighted Euclidean, each circle added
    assert distance(problem, [0, 0, 0], [0.6, 0.4, 0]) == pytest.approx(math.hypot(0.6, 0.4))
    assert distance(problem, [0, 0, 0], [0, 0, 1]) == pytest.approx(problem.distance_weights[2])
    # a second-order unicycle: a heading v_max / ω_max = 1 per radian, a speed v_max / a_max = 2 per m/s
    # (the span rule weighed each speed 2 m / 1 m/s: as much as crossing the workspace)
    assert bound(rest_problem(tmp_path)).distance_weights == pytest.approx((1, 1, 1, 2, 2), rel=1e-2)
    # where no rate is known, the span rule: theta's whole turn weighs the workspace's largest span, 2
    unknown = bound(scenario(tmp_path, DRIVE_TEXT))
    unknown.__dict__["top_rates"] = (0.0, 0.0, 0.0)  # (a cached property)
    assert unknown.distance_weights == pytest.approx((1.0, 1.0, 2 / (2 * math.pi)))
    given = bound(scenario(tmp_path, DRIVE_TEXT + "\n[plan.weights]\nx = 3\ntheta = 0.5\n"))
    assert given.distance_weights == pytest.approx((3.0, 1.0, 0.5))
    assert s_table(tmp_path, DRIVE_TEXT + "\n[plan.weights]\nx = 3\n").weights == {"x": 3.0}
    assert distance(given, [0, 0, 3.1], [0.1, 0, -3.1]) == pytest.approx(0.3 + 0.5 * (2 * math.pi - 6.2))


def s_table(tmp_path, text: str):
    s, _ = load(scenario(tmp_path, text))
    return s.tables["plan"]


WEIGHTS = "\n[plan.weights]\n"
WEIGHT_ERRORS = [
    # (replace this, with that), the key named, a part of the message
    ((WEIGHTS, WEIGHTS + "thetta = 1\n"), "plan.weights.thetta", "did you mean `theta`?"),
    ((WEIGHTS, WEIGHTS + "x = 0\n"), "plan.weights.x", "must be greater than 0"),
    ((WEIGHTS, WEIGHTS + "x = -1\n"), "plan.weights.x", "must be greater than 0"),
    ((WEIGHTS, WEIGHTS + 'x = "a"\n'), "plan.weights.x", "must be a number"),
    ((WEIGHTS, WEIGHTS + "x = 1e300\n"), "plan.weights.x", "out of range"),
    (('planner = "rrt"', 'planner = "rrt"\nweights = 1'), "plan.weights", "must be a table"),
]


@pytest.mark.parametrize(("edit", "key", "part"), WEIGHT_ERRORS, ids=[c[1] + ":" + c[2] for c in WEIGHT_ERRORS])
def test_a_wrong_weight_is_named(tmp_path, edit, key, part):
    old, new = edit
    text = (DRIVE_TEXT + WEIGHTS if old == WEIGHTS else DRIVE_TEXT).replace(old, new, 1)
    with pytest.raises(ScenarioError) as caught:
        bound(scenario(tmp_path, text))
    assert caught.value.key == key, caught.value.message
    assert part in caught.value.message and caught.value.fix and "\n" not in caught.value.message


def test_an_algebraic_configuration_has_no_weight(tmp_path):
    text = BART.read_text(encoding="utf-8").replace("[plan.weights]", "[plan.weights]\nx = 1", 1)
    with pytest.raises(ScenarioError) as caught:
        bound(scenario(tmp_path, text))
    assert caught.value.key == "plan.weights.x" and "algebraic" in caught.value.message, caught.value.message
    assert caught.value.fix


def test_a_goal_with_tolerances_of_its_own_is_read_and_judged(tmp_path):
    path = rest_problem(tmp_path)
    s, model = load(path)
    table = s.tables["plan"]
    assert table.goal == {"x": 1, "y": 0, "theta": 0, "v": 0, "w": 0}
    assert table.goal_tolerances == {"v": 0.05, "w": 0.05}
    problem = problems.bind_plan(s, model)
    assert problem.goal_tolerances == ((3, 0.05), (4, 0.05))
    # x, y in the ball of 0.2; theta within 0.3; v and w each within 0.05: scaled to the ball's 0.2
    assert problem.goal_distance([1, 0, 0, 0, 0]) == 0
    assert problem.goal_distance([1.12, 0.16, 0, 0, 0]) == pytest.approx(0.2)
    assert problem.goal_distance([1, 0, 0.15, 0, 0]) == pytest.approx(0.1)
    assert problem.goal_distance([1, 0, 0, 0.025, -0.04]) == pytest.approx(0.16)
    assert problem.goal_distance([1, 0, 0, 0.1, 0]) == pytest.approx(0.4) and not problem.reaches([1, 0, 0, 0.1, 0])
    assert problem.reaches([1.1, 0.1, -0.2, 0.04, -0.04])
    assert math.isnan(problem.goal_distance([1, 0, 0, math.nan, 0]))
    # plain numbers keep their meaning: the shared ball
    plain = bound(rest_problem(tmp_path, REST.replace("{ value = 0, tolerance = 0.05 }", "0")))
    assert plain.goal_tolerances == () and plain.goal_distance([1, 0, 0, 0.12, 0.16]) == pytest.approx(0.2)


GOAL_ERRORS = [
    ("v = { value = 0, tolerance = 0.05 }", "v = { tolerance = 0.05 }", "plan.goal.v.value", "missing"),
    ("v = { value = 0, tolerance = 0.05 }", "v = { value = 0 }", "plan.goal.v.tolerance", "missing"),
    ("v = { value = 0, tolerance = 0.05 }", "v = { value = 0, tol = 1 }", "plan.goal.v.tol", "unknown key"),
    ("v = { value = 0, tolerance = 0.05 }", "v = { value = 0, tolerance = 0 }", "plan.goal.v.tolerance", "than 0"),
    ("v = { value = 0, tolerance = 0.05 }", 'v = { value = "a", tolerance = 1 }', "plan.goal.v.value", "a number"),
    ("v = { value = 0, tolerance = 0.05 }", "v = { value = 0, tolerance = 2 }", "plan.goal.v.tolerance", "span"),
    ("v = { value = 0, tolerance = 0.05 }", "vv = { value = 0, tolerance = 0.05 }", "plan.goal.vv", "mean `v`"),
    ("theta = 0\ntol", "theta = { value = 0, tolerance = 4 }\ntol", "plan.goal.theta.tolerance", "half the period"),
    ("x = 1\ny = 0\ntheta = 0\ntolerance = 0.2", "tolerance = 0.2", "plan.goal.tolerance", "its own or is an angle"),
]


@pytest.mark.parametrize(("old", "new", "key", "part"), GOAL_ERRORS, ids=[c[2] + ":" + c[3] for c in GOAL_ERRORS])
def test_a_wrong_goal_tolerance_is_named(tmp_path, old, new, key, part):
    assert old in REST
    with pytest.raises(ScenarioError) as caught:
        bound(rest_problem(tmp_path, REST.replace(old, new, 1)))
    assert caught.value.key == key, caught.value.message
    assert part in caught.value.message and caught.value.fix and "\n" not in caught.value.message


def planned(path, seed: int) -> tuple[dict, list[dict[str, float]]]:
    """`dcml plan --format json` in its own process (OMPL takes one seed per process): its summary and path."""
    out = path.with_suffix(".csv")
    child = plan_command("--scenario", str(path), "--seed", str(seed), "--format", "json", "-o", str(out))
    stdout, stderr = child.communicate(timeout=300)
    assert child.returncode in (0, 1), stderr
    with out.open(encoding="utf-8") as f:
        rows = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
    return json.loads(stdout), rows


def test_a_second_order_unicycle_plans_from_rest_to_rest(tmp_path):
    """The goal names the full state: the plan ends there at rest (v and w within their 0.05), which
    the independent check confirms."""
    require_ompl()
    summary, rows = planned(rest_problem(tmp_path), 1)
    assert summary["solved"] and summary["check"]["passed"], summary["check"]
    end = rows[-1]
    assert abs(end["v"]) <= 0.05 and abs(end["w"]) <= 0.05
    assert math.hypot(end["x"] - 1, end["y"]) <= 0.2 and abs(math.remainder(end["theta"], math.tau)) <= 0.3


def test_a_plan_turns_across_the_seam_of_its_heading(tmp_path):
    """θ from 3 to -3 the short way, the heading kept near west by a constraint: the plan crosses
    θ = ±π and passes the check, and in the planner's distance the start is 2π - 6 from the goal's
    heading (the old real-line state space put it 6 away, the long way round)."""
    require_ompl()
    path = scenario(tmp_path, CROSSING)
    problem = bound(path)
    start = [problem.start[i] for i in problem.differential]
    goal = [-1.0, 0.0, -3.0]
    heading = problem.distance_weights[2]
    assert distance(problem, [-1, 0, 3], goal) == pytest.approx(heading * (2 * math.pi - 6))
    assert distance(problem, start, goal) < distance(problem, start, [-1, 0, 3 - 0.3])
    summary, rows = planned(path, 1)
    assert summary["solved"] and summary["check"]["passed"], summary["check"]
    headings = [row["theta"] for row in rows]
    steps = list(itertools.pairwise(headings))
    assert any(abs(b - a) > math.pi for a, b in steps)  # wrapped: across the seam
    turned = sum(math.remainder(b - a, math.tau) for a, b in steps)
    assert turned == pytest.approx(2 * math.pi - 6, abs=0.2)  # the short way, within the heading tolerance


def test_the_bart_example_weighs_its_headings_little():
    problem = bound(EXAMPLES / "bart-plan.toml")
    names = [problem.config_names[i] for i in problem.differential]
    weights = dict(zip(names, problem.distance_weights, strict=True))
    assert weights["phi_front"] == weights["phi_rear"] == 0.1 and weights["x_front"] == 1


def test_the_goal_samples_uniformly_within_each_tolerance_and_the_ball(tmp_path):
    """OMPL's goal bias draws from the goal region: every sample reaches the goal; v and w spread
    over their own ±0.05, x and y over the disc of 0.2 (uniform: 3/4 of them beyond half its radius)."""
    require_ompl()
    from dcml.planning import solve
    from dcml.planning.propagator import StatePropagator

    problem = bound(rest_problem(tmp_path))
    ob, oc, ou = solve.ompl()
    space, layout = solve.state_space(ob, problem)
    read, write = solve.access(space, layout)
    si = oc.SpaceInformation(space, oc.RealVectorControlSpace(space, 2))
    stepper = StatePropagator(problem, "python")
    goal = solve._goal(ob, ou, si, problem, stepper, layout, read, write)
    assert goal.couldSample()
    state = space.allocState()
    samples = []
    for _ in range(4000):
        goal.sampleGoal(state)
        samples.append(read(state))
    assert all(problem.reaches(z) for z in samples)
    far = sum(math.hypot(x - 1, y) > 0.1 for x, y, *_ in samples) / len(samples)
    assert far == pytest.approx(0.75, abs=0.04)
    speeds = [v for _, _, _, v, _ in samples]
    assert max(speeds) > 0.045 and min(speeds) < -0.045
    assert sum(abs(v) > 0.025 for v in speeds) / len(speeds) == pytest.approx(0.5, abs=0.04)


TURNS = """
/** A unicycle whose heading counts turns: periodic with period 1. */
BEGIN Turns
ACTION : v in [-1, 1], omega in [-0.3, 0.3];
CONFIG : x, y, theta periodic in [0, 1];
d(x) = v * cos(2 * pi * theta);
d(y) = v * sin(2 * pi * theta);
d(theta) = omega;
END;
"""


def test_a_circle_of_any_period_is_measured_in_its_own_units(tmp_path):
    """θ in [0, 1) wraps at 1: 0.95 and 0.05 are 0.1 apart (times θ's weight), and a state written
    to OMPL's SO(2) reads back as it was."""
    require_ompl()
    from dcml.planning import solve

    (tmp_path / "turns.dcml").write_text(TURNS, encoding="utf-8")
    text = DRIVE_TEXT.replace('file = "differential-drive.dcml"', 'file = "turns.dcml"').replace(
        "theta = 0\n", "theta = 0.5\n", 1
    )
    path = tmp_path / "turns.toml"
    path.write_text(text + "\n[plan.weights]\ntheta = 2\n", encoding="utf-8")
    problem = bound(path)
    assert problem.circular == (False, False, True)
    assert distance(problem, [1, 0.5, 0.95], [1, 0.5, 0.05]) == pytest.approx(2 * 0.1)
    ob, _, _ = solve.ompl()
    space, layout = solve.state_space(ob, problem)
    read, write = solve.access(space, layout)
    first, second = space.allocState(), space.allocState()
    write(first, [1.25, 0.5, 0.95])
    write(second, [0.5, 0.25, 0.3])  # read() recalls the last values written: read the first one afterwards
    assert read(first) == pytest.approx([1.25, 0.5, 0.95])
    assert space.getSubspace(1).getName() == "theta" and -math.pi <= space.getValueAddressAtIndex(first, 2) <= math.pi
