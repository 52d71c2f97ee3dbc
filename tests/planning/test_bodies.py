"""Bodies (issue 22, item 1): `[[plan.bodies]]` (a box, polygon or circle placed by DCML expressions)
and `plan.workspace` read and bound with every mistake named; exact collision of the oriented shapes
with circles, boxes and non-convex polygons, alike in Python and in the C checker; the motion between
two checked substeps judged by the clearance rule (a thin wall is not jumped), in the planner and in
the independent check."""

from __future__ import annotations

import json
import math
import random

import pytest
from dcml.planning import footprint, geometry
from dcml.planning.independent_check import check
from dcml.planning.propagator import StatePropagator
from dcml.scenario import ScenarioError
from dcml.simulation import native

from .helpers import EXAMPLES, NATIVE, bound, dcml_plan, edit, require_ompl

UNICYCLE = """
[model]
file = "unicycle.dcml"

[initial]
x = 0
y = 0
theta = 0

[plan]
planner = "rrt"
time_limit = 2
seed = 1
workspace = [-1, -1, 4, 1.5]

[plan.goal]
x = 3
y = 0
tolerance = 0.2

[plan.bounds]
x = [-1, 4]
y = [-1, 1.5]

[[plan.bodies]]
box = [-0.25, -0.125, 0.25, 0.125]

[[plan.obstacles]]
box = [1.2, -1, 1.6, 0.6]
"""

TRAILER = """
[model]
file = "car-trailer.dcml"

[initial]
x = 0
y = 0
theta = 0
theta1 = 0

[plan]
planner = "rrt"
time_limit = 2
seed = 1

[plan.goal]
x = 8
y = 0
tolerance = 0.5

[plan.bounds]
x = [-6, 12]
y = [-6, 6]

[[plan.bodies]]   # the car
box = [-0.5, -0.8, 3.5, 0.8]
heading = "theta"

[[plan.bodies]]   # the trailer, its axle L1 behind the hitch
box = [-0.8, -0.9, 1.6, 0.9]
x = "x - L1*cos(theta1)"
y = "y - L1*sin(theta1)"
heading = "theta1"

[[plan.obstacles]]
circle = [4, 4, 0.5]
"""


def test_bodies_and_the_workspace_are_read_and_bound(tmp_path):
    problem = bound(tmp_path, TRAILER)
    car, trailer = problem.bodies
    assert car.texts == ("x", "y", "theta")  # x and y: the plot's defaults
    assert trailer.texts == ("x - L1*cos(theta1)", "y - L1*sin(theta1)", "theta1")
    assert problem.points == ()  # bodies and no robot_points: no default disc
    y = [1.0, 2.0, 0.3, math.pi / 2]
    assert trailer.pose(y) == pytest.approx((1.0, 2.0 - 3.0, math.pi / 2))  # L1 = 3
    unicycle = bound(tmp_path, UNICYCLE)
    assert unicycle.workspace == (-1, -1, 4, 1.5)
    assert unicycle.bodies[0].texts == ("x", "y", "theta")
    with_discs = bound(tmp_path, edit(UNICYCLE, "seed = 1", 'seed = 1\nrobot_points = [["x", "y"]]'))
    assert with_discs.points == ((0, 1),)  # given explicitly: discs as well


BODY = "[[plan.bodies]]\nbox = [-0.25, -0.125, 0.25, 0.125]"
CORNERS_257 = str([[math.cos(k / 41), math.sin(k / 41)] for k in range(257)])
CASES = [
    ((BODY, BODY + '\nheading = "thetta"'), "plan.bodies[0].heading", "did you mean `theta`?"),
    ((BODY, BODY + '\nx = "x +"'), "plan.bodies[0].x", "not a DCML"),
    ((BODY, BODY + "\nx = 1"), "plan.bodies[0].x", "must be a string"),
    ((BODY, BODY + "\ncircle = [0, 0, 1]"), "plan.bodies[0]", "exactly one shape"),
    ((BODY, "[[plan.bodies]]\nbox = [0.25, -0.125, -0.25, 0.125]"), "plan.bodies[0].box", "below and left"),
    ((BODY, "[[plan.bodies]]\ncircle = [0, 0, -1]"), "plan.bodies[0].circle", "greater than 0"),
    ((BODY, "[[plan.bodies]]\npolygon = [[0, 0], [1, 0]]"), "plan.bodies[0].polygon", "at least 3 corners"),
    ((BODY, "[[plan.bodies]]\nbox = [-1e10, 0, 1, 1]"), "plan.bodies[0].box[0]", "out of range"),
    ((BODY, "[[plan.bodies]]\nsphere = [0, 0, 1]"), "plan.bodies[0].sphere", "unknown key"),
    ((BODY, f"[[plan.bodies]]\npolygon = {CORNERS_257}"), "plan.bodies[0].polygon", "more than the 256"),
    ((BODY, "", "seed = 1", "seed = 1\nbodies = []"), "plan.bodies", "is empty"),
    (("workspace = [-1, -1, 4, 1.5]", "workspace = [4, -1, -1, 1.5]"), "plan.workspace", "below and left"),
    (("workspace = [-1, -1, 4, 1.5]", "workspace = [-1, -1, 4]"), "plan.workspace", "needs 4 numbers"),
    (("workspace = [-1, -1, 4, 1.5]", "workspace = [-1, -1, 4, 2e9]"), "plan.workspace[3]", "out of range"),
    (("workspace = [-1, -1, 4, 1.5]", "workspace = [-0.2, -1, 4, 1.5]"), "initial", "outside the workspace"),
    (("box = [1.2, -1, 1.6, 0.6]", "box = [0.2, -1, 1.6, 0.6]"), "initial", "plan.bodies[0] touches"),
    (
        ("x = 3\ny = 0\n", "x = 3\ny = 0\ntheta = 0\n", "box = [1.2, -1, 1.6", "box = [2.8, -1, 2.9"),
        "plan.goal",
        "at the goal",
    ),
    (("x = 3\ny = 0\n", "x = 3.9\ny = 0\ntheta = 0\n"), "plan.goal", "outside the workspace"),
]


@pytest.mark.parametrize(("pairs", "key", "part"), CASES, ids=[f"{c[1]}:{c[2][:20]}" for c in CASES])
def test_each_mistake_names_the_key_and_a_fix(tmp_path, pairs, key, part):
    with pytest.raises(ScenarioError) as caught:
        bound(tmp_path, edit(UNICYCLE, *pairs))
    error = caught.value
    assert error.key == key, error.message
    assert part in error.message, error.message
    assert error.fix and "\n" not in error.message


# --- exact footprints --------------------------------------------------------------------------------

#: A non-convex polygon (a U open upwards) and others: the obstacles of the comparisons.
U_SHAPE = ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.7, 1.0), (0.7, 0.3), (0.3, 0.3), (0.3, 1.0), (0.0, 1.0))


def samples(kind: str, shape, n: int = 40) -> list[tuple[float, float]]:
    """Points on a placed body's boundary and inside it."""
    if kind == "circle":
        cx, cy, r = shape
        return [(cx + f * r * math.cos(a), cy + f * r * math.sin(a)) for f in (0.5, 1.0) for a in _angles(n)]
    found = []
    k = len(shape)
    for i in range(k):
        (ax, ay), (bx, by) = shape[i], shape[(i + 1) % k]
        found += [(ax + (bx - ax) * j / n, ay + (by - ay) * j / n) for j in range(n)]
    return found


def _angles(n: int) -> list[float]:
    return [2 * math.pi * j / n for j in range(n)]


def test_the_exact_distance_agrees_with_a_dense_sampling_of_the_body():
    """geometry.shapes of an oriented box, polygon or circle against a circle, a box and a non-convex
    polygon: ≤ 0 exactly when a sampled point of the body lies in the obstacle or the shapes' boundaries
    meet, otherwise the nearest sampled point's distance, from above."""
    rng = random.Random(2)
    obstacles = [("circle", (0.5, 0.5, 0.3)), ("box", (0.2, 0.1, 0.9, 0.6)), ("polygon", U_SHAPE)]
    bodies = [
        ("box", (-0.3, -0.1, 0.3, 0.1)),
        ("polygon", ((0, 0), (0.3, 0.05), (0.1, 0.25))),
        ("circle", (0.1, 0, 0.1)),
    ]
    touching = clear = 0
    for _ in range(3000):
        kind, data = rng.choice(bodies)
        okind, odata = rng.choice(obstacles)
        placed_kind, shape = geometry.place(
            kind, data, rng.uniform(-0.5, 1.5), rng.uniform(-0.5, 1.5), rng.uniform(-4, 4)
        )
        exact = geometry.shapes(placed_kind, shape, okind, odata)
        sampled = min(geometry.distance(okind, odata, x, y) for x, y in samples(placed_kind, shape))
        if exact <= 0:
            touching += 1
            # the obstacle is inside the body (no sampled point in it), or a sample lies in it
            assert sampled <= 1e-2 or _obstacle_inside(placed_kind, shape, okind, odata), (shape, okind)
        else:
            clear += 1
            assert sampled >= exact - 1e-12, (shape, okind, exact, sampled)
            assert sampled <= exact + 0.02  # the samples are 1/40 of an edge apart
    assert touching > 300 and clear > 300


def _obstacle_inside(kind: str, shape, okind: str, odata) -> bool:
    points = samples(okind, odata if okind == "circle" else geometry.corners(okind, odata))
    if kind == "circle":
        cx, cy, r = shape
        return all(math.hypot(x - cx, y - cy) <= r for x, y in points)
    return all(geometry.distance("polygon", shape, x, y) <= 0 for x, y in points)


def test_touching_counts_and_a_hair_away_is_clear():
    box = ("box", (-0.5, -0.25, 0.5, 0.25))
    for okind, odata in [("box", (1.0, -1.0, 2.0, 1.0)), ("polygon", ((1.0, -1.0), (2.0, 0.0), (1.0, 1.0)))]:
        kind, shape = geometry.place(*box, 0.5, 0.0, 0.0)  # its front edge on x = 1
        assert geometry.shapes(kind, shape, okind, odata) <= 0
        kind, shape = geometry.place(*box, 0.5 - 1e-9, 0.0, 0.0)
        assert 0 < geometry.shapes(kind, shape, okind, odata) < 2e-9
    # a box turned 45 degrees reaching into a box obstacle with a corner only: no corner of the obstacle
    # is inside it and none of its corners at the obstacle's; the edges cross
    kind, shape = geometry.place("box", (-0.5, -0.5, 0.5, 0.5), 0.0, 0.0, math.pi / 4)
    assert geometry.shapes(kind, shape, "box", (0.6, -0.05, 3.0, 0.05)) == 0.0
    assert geometry.shapes(kind, shape, "box", (0.72, -0.05, 3.0, 0.05)) > 0
    # a body inside the U's opening touches none of it; one across the U's arm does
    assert geometry.shapes(*geometry.place("box", (-0.1, -0.1, 0.1, 0.1), 0.5, 0.7, 0.3), "polygon", U_SHAPE) > 0
    assert geometry.shapes(*geometry.place("box", (-0.1, -0.02, 0.6, 0.02), 0.5, 0.7, 0.0), "polygon", U_SHAPE) == 0
    # the obstacle wholly inside the body
    assert geometry.shapes(*geometry.place("box", (-2, -2, 2, 2), 0.5, 0.5, 0.1), "polygon", U_SHAPE) == 0


@NATIVE
def test_the_c_checker_agrees_with_problem_valid_on_bodies_including_grazing_ones(tmp_path):
    """Random poses of a car and its trailer (boxes) and a circle body among circles, boxes and
    non-convex polygons in a workspace, and poses a hair (1e-7) either side of touching: the C checker
    and `PlanningProblem.valid` judge alike."""
    rng = random.Random(4)
    parts = []
    for _ in range(60):
        x, y = rng.uniform(-5, 11), rng.uniform(-3.5, 5)
        kind = rng.choice(["circle", "box", "polygon"])
        if kind == "circle":
            parts.append(f"circle = [{x}, {y}, {rng.uniform(0.1, 0.8)}]")
        elif kind == "box":
            parts.append(f"box = [{x}, {y}, {x + rng.uniform(0.1, 1.5)}, {y + rng.uniform(0.1, 1.5)}]")
        else:
            s = rng.uniform(0.3, 1.2)
            parts.append("polygon = [" + ", ".join(f"[{x + s * a}, {y + s * b}]" for a, b in U_SHAPE) + "]")
    text = edit(
        TRAILER,
        "[[plan.obstacles]]\ncircle = [4, 4, 0.5]\n",
        "".join(f"\n[[plan.obstacles]]\n{p}\n" for p in parts),
        "seed = 1",
        'seed = 1\nworkspace = [-6, -6, 12, 6]\nrobot_radius = 0.3\nrobot_points = [["x", "y"]]',
        "[[plan.bodies]]   # the car",
        '[[plan.bodies]]\ncircle = [0.5, 0.2, 0.3]\nx = "x + 1"\n\n[[plan.bodies]]   # the car',
        "x = 0\ny = 0\ntheta = 0\ntheta1 = 0",
        "x = -1.5\ny = -5\ntheta = 0\ntheta1 = 0",
        "x = 8\ny = 0\n",
        "x = -1\ny = -4.8\n",
    )
    problem = bound(tmp_path, text)
    stepper = StatePropagator(problem, "native")
    states = [[rng.uniform(-6, 12), rng.uniform(-6, 6), rng.uniform(-4, 4), rng.uniform(-4, 4)] for _ in range(3000)]
    grazing = 0
    for _ in range(6000):  # bisect onto the boundary between an allowed and a refused pose, then a hair off it
        a, b = rng.choice(states), rng.choice(states)
        ga, gb = problem.valid(a) is None, problem.valid(b) is None
        if ga == gb:
            continue
        for _ in range(50):
            mid = [(p + q) / 2 for p, q in zip(a, b, strict=True)]
            if (problem.valid(mid) is None) == ga:
                a = mid
            else:
                b = mid
        states += [a, b, [v + 1e-7 for v in a], [v - 1e-7 for v in b]]
        grazing += 1
        if grazing >= 400:
            break
    verdicts = set()
    for z in states:
        y = stepper.full(z)  # the angles wrapped, as the planner judges them
        expected = problem.valid(y) is None
        assert stepper.allowed(z) == expected, (z, problem.valid(y))
        verdicts.add(expected)
    assert verdicts == {True, False} and grazing >= 200


# --- no clipping between checks ----------------------------------------------------------------------

WALL = """
[model]
file = "unicycle.dcml"

[initial]
x = 0
y = 0
theta = 0

[plan]
step = 0.1          # 4 substeps of 0.025 s: at 1 m/s 2.5 cm apart
robot_radius = 0.004

[plan.goal]
x = 1
y = 0

[plan.bounds]
x = [-1, 2]
y = [-1, 1]

[[plan.obstacles]]  # a wall 1 cm thick across the way
box = [0.06, -1, 0.07, 1]
"""


def states_at_substeps(problem, stepper, z):
    return [stepper.full(z)]


@pytest.mark.parametrize("engine", [pytest.param("native", marks=NATIVE), "python"])
def test_a_thin_wall_between_two_substeps_is_not_jumped(tmp_path, engine):
    """At 1 m/s a disc of 4 mm crosses the 1 cm wall between the substeps at 0.05 and 0.075 m, both
    clear of it: the step is refused (the old checker judged only the substeps, and let it through).
    Slower, the same step stops short of the wall and is allowed."""
    problem = bound(tmp_path, WALL)
    stepper = StatePropagator(problem, engine)
    start = [0.0, 0.0, 0.0]
    stepper.step(start, [1.0, 0.0], 0.1)  # x: 0.025, 0.05, 0.075, 0.1 — none touches the wall
    assert stepper.refused
    stepper.step(start, [0.5, 0.0], 0.1)  # to x = 0.05, short of the wall (0.006 to spare at the end)
    assert not stepper.refused
    body = bound(tmp_path, edit(WALL, "robot_radius = 0.004", "[[plan.bodies]]\ncircle = [0, 0, 0.004]"))
    stepper = StatePropagator(body, engine)
    stepper.step(start, [1.0, 0.0], 0.1)
    assert stepper.refused


def test_the_check_catches_a_plan_through_a_thin_wall(tmp_path):
    """The independent check samples the re-simulated motion at the substeps (x = 0.05, 0.075 clear of
    the wall): the clearance rule between the samples finds the crossing."""
    problem = bound(tmp_path, WALL)
    controls = [([1.0, 0.0], 0.1)]
    states = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]
    verdict = check(problem, controls, states, 4)
    assert not verdict.clear_of_obstacles and "plan.obstacles[0]" in verdict.first_problem, verdict.first_problem
    slow = check(problem, [([0.5, 0.0], 0.1)], [[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]], 4)
    assert slow.clear_of_obstacles, slow.first_problem


def test_the_rule_subdivides_near_an_obstacle_and_allows_a_clear_pass(tmp_path):
    """Close to (but clear of) the wall the coarse substeps fail the rule and the finer integration
    clears them: the step is allowed and ends where the finer integration does (within RK4's error)."""
    problem = bound(tmp_path, edit(WALL, "box = [0.06, -1, 0.07, 1]", "box = [0.06, 0.0045, 0.07, 1]"))
    for engine in ["python", *(["native"] if native.unavailable() is None else [])]:
        stepper = StatePropagator(problem, engine)
        end = stepper.step([0.0, 0.0, 0.0], [1.0, 0.0], 0.1)  # passes 0.5 mm under the wall's end
        assert not stepper.refused, engine
        assert end == pytest.approx([0.1, 0.0, 0.0], abs=1e-12)
    a, b = [0.05, 0.0, 0.0], [0.075, 0.0, 0.0]
    assert not footprint.swept(problem, a, b)  # 0.0005 + 0.0005 of clearance is less than the 0.025 moved
    assert footprint.swept(problem, [0.05, 0.0, 0.0], [0.0505, 0.0, 0.0])


@NATIVE
def test_native_and_python_propagators_agree_with_bodies(tmp_path):
    problem = bound(tmp_path, UNICYCLE)
    native_stepper, python = StatePropagator(problem, "native"), StatePropagator(problem, "python")
    generated = python._generated
    rng = random.Random(9)
    refused = allowed = split = 0
    for _ in range(600):
        z = [rng.uniform(-1, 4), rng.uniform(-1, 1.5), rng.uniform(-3, 3)]
        u = [rng.uniform(-1, 1), rng.uniform(-2, 2)]
        a, b = native_stepper.step(z, u, 0.3), python.step(z, u, 0.3)
        assert native_stepper.refused == python.refused, z
        assert max(abs(p - q) for p, q in zip(a, b, strict=True)) < 1e-12
        plain = generated.project(list(z))
        for _ in range(4):
            plain = generated.step_rk4(plain, u, 0.075)
        refused += python.refused
        allowed += not python.refused
        split += not python.refused and plain != b  # a substep integrated again more finely
    assert refused > 20 and allowed > 20 and split > 5, (refused, allowed, split)


# --- the example and the plot ------------------------------------------------------------------------


def test_the_car_trailer_park_example_is_planned_and_verified(tmp_path):
    require_ompl()
    picture = tmp_path / "park.png"
    result = dcml_plan(
        "--scenario", str(EXAMPLES / "car-trailer-park.toml"), "--format", "json", "--plot", str(picture)
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["solved"] and summary["check"]["passed"] and summary["check"]["clear_of_obstacles"]
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_plot_draws_each_body_as_its_shape_and_fits_the_workspace():
    from dcml.planning import plan_plot
    from matplotlib.figure import Figure

    axes = Figure().add_subplot()
    poses = [[0.0, 0.0, 0.0], [1.0, 0.5, math.pi / 2], [2.0, 1.0, math.pi]]
    drawing = {
        "bodies": [{"key": "plan.bodies[0]", "kind": "box", "data": (-0.5, -0.25, 0.5, 0.25), "poses": poses}],
        "workspace": (-1.0, -1.0, 4.0, 2.0),
        "area": None,
    }
    plan_plot._bodies(axes, drawing, [0, 1, 2])
    drawn = [path.vertices[:4].tolist() for c in axes.collections for path in c.get_paths()]
    expected = [list(map(list, geometry.place("box", (-0.5, -0.25, 0.5, 0.25), *p)[1])) for p in poses]
    assert sorted(map(str, drawn)) == sorted(map(str, expected))  # the middle one faint, start and end strong
    plan_plot._limits(axes, drawing)
    pad = 0.03 * 5
    assert axes.get_xlim() == pytest.approx((-1 - pad, 4 + pad)) and axes.get_ylim() == pytest.approx(
        (-1 - pad, 2 + pad)
    )
    assert axes.get_aspect() == 1.0


MORE = """[[plan.obstacles]]
circle = [2.5, 0.8, 0.3]

[[plan.obstacles]]  # non-convex
polygon = [[2.2, -1], [3.2, -1], [3.2, -0.4], [2.7, -0.8], [2.2, -0.4]]

[[plan.obstacles]]"""


def test_a_step_the_rule_allows_is_clear_at_every_point_of_a_fine_integration(tmp_path):
    """Steps of a box body turning and driving near obstacles (the substeps often integrated again more
    finely): every allowed one, integrated again at 128 points per substep, is clear at each of them."""
    problem = bound(tmp_path, edit(UNICYCLE, "[[plan.obstacles]]", MORE))
    stepper = StatePropagator(problem, "python", margin=1e-4)
    generated = stepper._generated
    rng = random.Random(12)
    checked = 0
    while checked < 40:
        z = [rng.uniform(0.5, 3.5), rng.uniform(-0.8, 1.3), rng.uniform(-3, 3)]
        if problem.valid(z, 1e-4) is not None:
            continue
        u = [rng.choice([-1, 1]), rng.uniform(-2, 2)]
        stepper.step(z, u, 0.2)
        if stepper.refused:
            continue
        near = min(footprint.clearance(problem, y, footprint.poses(problem, y), 0, 0.0, 1.0) for y in stepper.motion)
        if near > 0.05:  # far from everything: not this test's point
            continue
        for a in stepper.motion[:-1]:
            y = a
            for _ in range(128):
                y = generated.step_rk4(y, u, 0.05 / 128)
                assert problem.valid(y) is None, (z, u, problem.valid(y))
        checked += 1
