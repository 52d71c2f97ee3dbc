"""The anytime pipeline: shortcutting never makes a plan dearer and keeps it valid; trajectory
optimization (CasADi multiple shooting) of a first-order unicycle around an obstacle lowers the
time well below the RRT plan's and passes the independent check, with controls of any duration;
an optimized plan that fails verification gives way to the verified earlier one; a heading that
crosses ±π inside the optimizer is no jump; the scenario's keys are read and checked."""

from __future__ import annotations

import itertools
import json
import math
import time

import pytest
from dcml import planning
from dcml.jobs.plan import text
from dcml.planning import shooting as optimizing
from dcml.planning import solve as solving
from dcml.planning import timing
from dcml.planning.independent_check import check
from dcml.planning.propagator import StatePropagator
from dcml.planning.shortcut import Candidate, objective_cost, propagate, shortcut
from dcml.scenario import ScenarioError

from .helpers import bind, require_ompl

UNICYCLE = """
BEGIN Uni
ACTION : v in [-0.5, 0.5], omega in [-0.5, 0.5];
CONFIG : x, y, theta periodic;
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = omega;
END;
"""

AROUND = """
[model]
file = "uni.dcml"

[initial]
x = 0
y = 0
theta = 0

[plan]
planner = "rrt"
time_limit = 40
seed = 1
robot_radius = 0.1

[plan.goal]
x = 4
y = 0
tolerance = 0.1

[plan.bounds]
x = [-1, 5]
y = [-2, 2]

[[plan.obstacles]]
circle = [2, 0, 0.5]
"""


def bound(tmp_path, text: str):
    """(scenario, problem) of `text` over the unicycle UNICYCLE (uni.dcml in `tmp_path`)."""
    (tmp_path / "uni.dcml").write_text(UNICYCLE, encoding="utf-8")
    (tmp_path / "uni.toml").write_text(text, encoding="utf-8")
    return bind(tmp_path / "uni.toml")


def candidate(problem, stepper, controls) -> Candidate:
    z0 = [problem.start[i] for i in problem.differential]
    kept, states, full = propagate(problem, stepper, z0, controls, stop_at_goal=False)
    return Candidate(kept, states, full, objective_cost(problem, problem.table.objective)(kept, full))


def verified(problem, stepper, plan: Candidate):
    return check(problem, plan.controls, plan.states, stepper.substeps, full=stepper.full)


# a wasteful plan around the obstacle's lower side: a wiggle, a pause, a detour
DETOUR = [
    ([0.5, -0.5], 1.5),
    ([0.5, 0.5], 0.5),  # a wiggle back
    ([0.0, 0.0], 2.0),  # standing still
    ([0.5, 0.0], 2.0),
    ([0.5, 0.5], 2.0),
    ([0.5, 0.0], 2.5),  # ends 0.35 from the goal
]


def test_shortcutting_never_makes_a_plan_dearer_and_keeps_it_valid(tmp_path):
    _, problem = bound(tmp_path, AROUND.replace("y = 0\ntolerance = 0.1", "y = 0\ntolerance = 0.5"))
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    plan = candidate(problem, stepper, DETOUR)
    assert verified(problem, stepper, plan).passed
    price = objective_cost(problem, problem.table.objective)
    for seed in range(4):
        found = shortcut(problem, stepper, plan, price, tries=200, seed=seed)
        assert found.cost <= plan.cost
        assert found.cost == pytest.approx(price(found.controls, found.full))
        assert all(timing.whole(d, problem.table.step) for _, d in found.controls)  # still the planner's steps
        assert verified(problem, stepper, found).passed
    assert found.cost < plan.cost - 2.0  # the pause, at least, is gone


def test_shortcut_tries_are_seeded_so_a_plan_repeats(tmp_path):
    _, problem = bound(tmp_path, AROUND.replace("y = 0\ntolerance = 0.1", "y = 0\ntolerance = 0.5"))
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    plan = candidate(problem, stepper, DETOUR)
    price = objective_cost(problem, problem.table.objective)
    first, again = (shortcut(problem, stepper, plan, price, tries=100, seed=3) for _ in range(2))
    assert first.controls == again.controls


def test_a_loaded_machine_does_not_cut_a_seeded_shortcut_short(tmp_path, monkeypatch):
    """The budget is a safety counted in this thread's processor time: a wall clock that races ahead (a
    machine at load 12, where 5 s of work takes 30 s) leaves the seeded tries, and so the plan, as they are."""
    _, problem = bound(tmp_path, AROUND.replace("y = 0\ntolerance = 0.1", "y = 0\ntolerance = 0.5"))
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    plan = candidate(problem, stepper, DETOUR)
    price = objective_cost(problem, problem.table.objective)
    quiet = shortcut(problem, stepper, plan, price, tries=100, budget=30.0, seed=3)
    wall = iter(range(0, 10**9, 100))  # 100 s of wall clock gone at every look
    monkeypatch.setattr(time, "monotonic", lambda: float(next(wall)))
    loaded = shortcut(problem, stepper, plan, price, tries=100, budget=30.0, seed=3)
    assert quiet.controls != plan.controls and loaded.controls == quiet.controls


def test_optimizing_a_unicycle_around_an_obstacle_beats_the_rrt_plan_and_passes_the_check(tmp_path):
    require_ompl()
    pytest.importorskip("casadi", reason="the plan extra's casadi is not installed")
    s, problem = bound(tmp_path, AROUND)
    result = planning.plan(problem, figure=s.plot)
    names = [p.name for p in result.phases]
    assert names == ["planner", "shortcut", "optimize"], result.phases
    planner, shortcut_phase, optimize_phase = result.phases
    assert planner.verified and shortcut_phase.cost <= planner.cost
    assert result.phase == "optimize" and result.solved and result.check.passed, optimize_phase.note
    assert result.cost < 0.6 * planner.cost, result.phases  # markedly: RRT's took 37 s, the optimum about 10
    assert result.cost == pytest.approx(result.times[-1]) and result.objective == {"time": 1.0}
    # piecewise constant on intervals of T/N, not multiples of the step: times, path and CSV follow
    durations = [d for _, d in result.controls]
    assert not all(timing.whole(d, problem.table.step) for d in durations)
    assert sum(durations) == pytest.approx(result.times[-1], abs=1e-12)
    assert len(result.times) == len(result.path) and all(b > a for a, b in itertools.pairwise(result.times))
    assert max(b - a for a, b in itertools.pairwise(result.times)) <= problem.table.step + 1e-12
    assert len(result.csv_text().splitlines()) == len(result.path) + 1
    summary = json.loads(json.dumps(result.summary()))
    assert summary["phase"] == "optimize" and summary["cost"] == result.cost
    assert [p["name"] for p in summary["phases"]] == names and summary["phases"][2]["verified"]
    assert summary["duration"] == pytest.approx(result.times[-1])
    # the check again, from the reported controls alone
    controls = [([c[a] for a in problem.action_names], d) for c, d in result.controls]
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    again = candidate(problem, stepper, controls)
    assert verified(problem, stepper, again).passed


def test_an_optimized_plan_that_fails_verification_gives_way_to_the_verified_earlier_one(tmp_path, monkeypatch):
    require_ompl()
    pytest.importorskip("casadi", reason="the plan extra's casadi is not installed")
    monkeypatch.setattr(optimizing, "CLEARANCE", -0.05)  # the optimizer lets the robot cut into the obstacle
    s, problem = bound(tmp_path, AROUND.replace("time_limit = 40", "time_limit = 25"))
    result = planning.plan(problem, figure=s.plot)
    optimize_phase = result.phases[-1]
    assert optimize_phase.name == "optimize" and optimize_phase.note, result.phases
    assert result.phase in ("planner", "shortcut") and result.solved and result.check.passed
    assert "the shortcut's is kept" in optimize_phase.note or "the planner's is kept" in optimize_phase.note
    assert "refuse" in optimize_phase.note or "failed the check" in optimize_phase.note
    assert result.cost == result.phases[-2].cost == pytest.approx(result.times[-1])


def _stopping_near_the_goal(problem, controls):
    """A planner that stops with an approximate solution: the plan of `controls`, as OMPL gives one."""
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    plan = candidate(problem, stepper, controls)
    distance = problem.goal_distance(plan.full[-1])
    solution = solving.Solution("Approximate solution", False, True, 0.5, plan.controls, plan.states, [], 1, distance)
    return lambda *args, **kwargs: solution


def test_a_near_miss_of_the_planner_is_closed_by_the_optimizer_and_verified(tmp_path, monkeypatch):
    """The planner stops 0.35 from the goal (2.3 tolerances of 0.15, within NEAR_MISS): the optimizer's
    goal constraint brings the plan in, the independent check passes, and the result says the
    optimizer solved it; 0.35 from a goal of tolerance 0.1 (3.5 tolerances) is left unsolved."""
    require_ompl()
    pytest.importorskip("casadi", reason="the plan extra's casadi is not installed")
    from dcml.planning import run

    s, problem = bound(tmp_path, AROUND.replace("y = 0\ntolerance = 0.1", "y = 0\ntolerance = 0.15"))
    monkeypatch.setattr(solving, "solve", _stopping_near_the_goal(problem, DETOUR))
    result = planning.plan(problem, figure=s.plot, engine="native")
    planner_phase, shortcut_phase, optimize_phase = result.phases
    assert not result.exact and result.status == "Approximate solution"
    assert not planner_phase.verified and "near miss" in shortcut_phase.note
    assert result.solved and result.solved_by == "optimize" and result.phase == "optimize", optimize_phase.note
    assert optimize_phase.verified and result.check.passed and result.check.reaches_goal
    assert result.goal_distance <= problem.table.tolerance
    summary = json.loads(json.dumps(result.summary()))
    assert summary["solved"] and summary["solved_by"] == "optimize" and not summary["exact"]
    printed = text(summary | {"file": "uni.toml", "written": {}})
    assert "solved — approximate solution by rrt, brought into the goal by the optimizer" in printed
    # the check again, from the reported controls alone
    controls = [([c[a] for a in problem.action_names], d) for c, d in result.controls]
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    assert verified(problem, stepper, candidate(problem, stepper, controls)).passed

    s, far = bound(tmp_path, AROUND)  # tolerance 0.1: the same end is 3.5 tolerances away
    assert run.NEAR_MISS * far.table.tolerance < 0.35
    monkeypatch.setattr(solving, "solve", _stopping_near_the_goal(far, DETOUR))
    result = planning.plan(far, figure=s.plot, engine="native")
    assert not result.solved and result.solved_by is None and result.phase == "planner"
    assert [p.note for p in result.phases[1:]] == ["skipped: the planner's plan is not verified"] * 2
    assert result.summary()["solved_by"] is None


def test_a_heading_crossing_pi_inside_the_optimizer_is_no_jump(tmp_path):
    """From θ = 2.9 the robot turns left past π (θ wraps to -π and on): with the wrapped step a
    defect across the seam would be off by 2π and IPOPT would not converge."""
    pytest.importorskip("casadi", reason="the plan extra's casadi is not installed")
    text = AROUND.replace("theta = 0", "theta = 2.9").replace("[[plan.obstacles]]\ncircle = [2, 0, 0.5]", "")
    text = text.replace("x = 4\ny = 0\ntolerance = 0.1", "x = -2.49\ny = -0.79\ntheta = -2.28\ntolerance = 0.1")
    text = text.replace("x = [-1, 5]", "x = [-3, 5]")
    _, problem = bound(tmp_path, text)
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    slow = candidate(problem, stepper, [([0.25, 0.1], 11.0)])  # θ: 2.9 → 4.0, i.e. -2.28 wrapped
    thetas = [y[2] for y in slow.full]
    assert max(thetas) > 3.0 and min(thetas) < -3.0  # the warm start itself crosses the seam
    assert problem.reaches(slow.full[-1]) and verified(problem, stepper, slow).passed
    price = objective_cost(problem, problem.table.objective)
    found, note = optimizing.optimize(
        problem,
        stepper,
        slow,
        price,
        lambda plan: verified(problem, stepper, plan),
        deadline=math.inf,
        settings=optimizing.Settings(starts=("plan",)),
    )
    assert found is not None, note
    plan, judged = found
    assert judged.passed and plan.cost < 0.7 * slow.cost, note
    thetas = [y[2] for y in plan.full]
    assert max(thetas) > 3.0 and min(thetas) < -3.0  # it crossed the seam too, wrapped in the output


def test_action_rates_bound_the_optimized_controls(tmp_path):
    pytest.importorskip("casadi", reason="the plan extra's casadi is not installed")
    text = AROUND.replace("[[plan.obstacles]]\ncircle = [2, 0, 0.5]", "[plan.action_rates]\nv = 0.2\nomega = 0.4")
    text = text.replace("x = 4\ny = 0\ntolerance = 0.1", "x = 1\ny = 1\ntolerance = 0.1")
    _, problem = bound(tmp_path, text)
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    start = candidate(problem, stepper, [([0.25, 0.0], 4.0), ([0.0, 0.5], math.pi), ([0.25, 0.0], 4.0)])
    assert problem.reaches(start.full[-1])
    found, note = optimizing.optimize(
        problem,
        stepper,
        start,
        objective_cost(problem, problem.table.objective),
        lambda plan: verified(problem, stepper, plan),
        deadline=math.inf,
        settings=optimizing.Settings(starts=("plan",)),
    )
    assert found is not None, note
    plan, _ = found
    assert plan.cost < start.cost
    for (a, d), (b, _) in itertools.pairwise(plan.controls):
        assert abs(b[0] - a[0]) <= 0.2 * d * (1 + 1e-6) + 1e-9
        assert abs(b[1] - a[1]) <= 0.4 * d * (1 + 1e-6) + 1e-9


def test_without_casadi_the_optimize_phase_is_skipped_with_a_note(tmp_path, monkeypatch):
    import builtins

    _, problem = bound(tmp_path, AROUND)
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    plan = candidate(problem, stepper, DETOUR)
    real = builtins.__import__

    def no_casadi(name, *args, **kwargs):
        if name == "casadi" or name.startswith("casadi."):
            raise ImportError("No module named 'casadi'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_casadi)
    found, note = optimizing.optimize(problem, stepper, plan, lambda c, f: 0.0, lambda p: None, deadline=math.inf)
    assert found is None and note == optimizing.MISSING_CASADI and "pip install -e '.[plan]'" in note


def test_the_objective_optimize_and_action_rates_are_read(tmp_path):
    _, problem = bound(tmp_path, AROUND.replace("seed = 1", 'seed = 1\nobjective = "effort"\noptimize = false'))
    assert problem.table.objective == {"effort": 1.0} and problem.table.optimize is False
    _, problem = bound(tmp_path, AROUND.replace("seed = 1", "seed = 1\nobjective = { time = 1, effort = 0.1 }"))
    assert problem.table.objective == {"time": 1.0, "effort": 0.1} and problem.table.optimize is True
    _, problem = bound(tmp_path, AROUND + "\n[plan.action_rates]\nv = 1.0\n")
    assert problem.table.action_rates == {"v": 1.0}
    assert bound(tmp_path, AROUND)[1].table.objective == {"time": 1.0}  # the default


def test_a_length_needs_a_plane(tmp_path):
    text = AROUND.replace("seed = 1", 'seed = 1\nobjective = "length"') + '\n[plot]\nx = "theta"\ny = "omega"\n'
    with pytest.raises(ScenarioError) as caught:
        bound(tmp_path, text.replace("robot_radius = 0.1", 'robot_radius = 0.1\nrobot_points = [["x", "y"]]'))
    assert caught.value.key == "plan.objective" and "length in the plane" in caught.value.message


@pytest.mark.parametrize(
    ("edit", "key", "part"),
    [
        ('objective = "speed"', "plan.objective", "unknown value `speed`"),
        ("objective = 3", "plan.objective", "a string or a table"),
        ("objective = { time = 1, efort = 1 }", "plan.objective.efort", "did you mean `effort`"),
        ("objective = { time = -1 }", "plan.objective.time", "must lie in"),
        ("objective = { time = 0 }", "plan.objective", "weighs nothing"),
        ('optimize = "yes"', "plan.optimize", "true or false"),
        ("action_rates = 2", "plan.action_rates", "must be a table"),
        ("[plan.action_rates]\nomgea = 1", "plan.action_rates.omgea", "did you mean `omega`"),
        ("[plan.action_rates]\nv = 0", "plan.action_rates.v", "greater than 0"),
    ],
)
def test_mistakes_in_the_new_keys_name_the_key_and_a_fix(tmp_path, edit, key, part):
    text = AROUND.replace("seed = 1", f"seed = 1\n{edit}") if not edit.startswith("[") else AROUND + edit
    with pytest.raises(ScenarioError) as caught:
        bound(tmp_path, text)
    assert caught.value.key == key and part in caught.value.message, caught.value.message
    assert caught.value.fix and "\n" not in caught.value.message


def test_stopping_stops_ipopt_too(tmp_path):
    pytest.importorskip("casadi", reason="the plan extra's casadi is not installed")
    text = AROUND.replace("theta = 0", "theta = 2.9").replace("[[plan.obstacles]]\ncircle = [2, 0, 0.5]", "")
    text = text.replace("x = 4\ny = 0\ntolerance = 0.1", "x = -2.49\ny = -0.79\ntheta = -2.28\ntolerance = 0.1")
    _, problem = bound(tmp_path, text.replace("x = [-1, 5]", "x = [-3, 5]"))
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    slow = candidate(problem, stepper, [([0.25, 0.1], 11.0)])
    asked = []

    def stop() -> bool:
        asked.append(1)
        return len(asked) > 3  # the optimizer's own question first, then IPOPT's after each iteration

    found, note = optimizing.optimize(
        problem,
        stepper,
        slow,
        objective_cost(problem, problem.table.objective),
        lambda plan: verified(problem, stepper, plan),
        deadline=math.inf,
        should_stop=stop,
        settings=optimizing.Settings(starts=("plan",)),
    )
    assert found is None and "User_Requested_Stop" in note and len(asked) == 4, note


def _corners(x, y, heading, box):
    x0, y0, x1, y1 = box
    c, s = math.cos(heading), math.sin(heading)
    return [(x + c * px - s * py, y + s * px + c * py) for px, py in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]


def _overlap(a, b) -> bool:
    """Whether two convex polygons overlap (no separating axis among their edges' normals)."""
    for polygon in (a, b):
        for (px, py), (qx, qy) in zip(polygon, polygon[1:] + polygon[:1], strict=True):
            nx, ny = qy - py, px - qx
            pa, pb = [nx * u + ny * v for u, v in a], [nx * u + ny * v for u, v in b]
            if max(pa) < min(pb) or max(pb) < min(pa):
                return False
    return True


def test_a_box_body_is_kept_clear_of_a_box_obstacle_by_separating_lines(tmp_path):
    """A 0.5 × 0.25 m box body (`request.Body`, placed at the plot's x, y, heading) round a box
    obstacle: the optimized motion keeps every corner out, at each of the propagator's steps."""
    import dataclasses

    from dcml.planning.request import Body

    pytest.importorskip("casadi", reason="the plan extra's casadi is not installed")
    text = AROUND.replace("circle = [2, 0, 0.5]", "box = [1.3, -1.0, 1.7, 0.3]").replace("robot_radius = 0.1", "")
    _, problem = bound(tmp_path, text.replace("x = 4\ny = 0\ntolerance = 0.1", "x = 3.46\ny = 0\ntolerance = 0.1"))
    box = (-0.25, -0.125, 0.25, 0.125)
    body = Body("box", box, None, None, None, "plan.bodies[0]")
    problem = dataclasses.replace(problem, table=dataclasses.replace(problem.table, bodies=(body,)))
    obstacle = _corners(1.5, -0.35, 0.0, (-0.2, -0.65, 0.2, 0.65))  # the box obstacle's corners
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    over = [([0.5, 0.5], 1.5), ([0.5, 0.0], 1.0), ([0.5, -0.5], 3.0), ([0.5, 0.0], 1.0), ([0.5, 0.5], 1.5)]
    start = candidate(problem, stepper, over)
    assert problem.reaches(start.full[-1])

    def clear(plan) -> bool:
        return not any(_overlap(_corners(y[0], y[1], y[2], box), obstacle) for y in plan.full)

    assert clear(start)
    found, note = optimizing.optimize(
        problem,
        stepper,
        start,
        objective_cost(problem, problem.table.objective),
        lambda plan: verified(problem, stepper, plan),
        deadline=math.inf,
        settings=optimizing.Settings(starts=("plan",)),
    )
    assert found is not None, note
    plan, _ = found
    assert plan.cost < 0.9 * start.cost and clear(plan), note
    # the same motion with the robot a point (no body): the optimizer cuts closer to the box
    point = dataclasses.replace(problem, table=dataclasses.replace(problem.table, bodies=()))
    found, note = optimizing.optimize(
        point,
        stepper,
        start,
        objective_cost(point, point.table.objective),
        lambda plan: verified(point, stepper, plan),
        deadline=math.inf,
        settings=optimizing.Settings(starts=("plan",)),
    )
    assert found is not None and not clear(found[0]) and found[0].cost < plan.cost, note


def test_the_check_takes_controls_of_any_duration(tmp_path):
    """An optimized plan's controls last T/N, not whole steps: the schedule keeps them as they are
    (it rounded 0.25 s to 0.2 and 0.37 to 0.4 before) and the check compares at the right times."""
    from dcml.planning.independent_check import schedule

    _, problem = bound(tmp_path, AROUND)
    controls = [([0.5, 0.0], 0.25), ([0.5, 0.2], 0.37)]
    assert [t for t, _ in schedule(problem, controls)] == [0.25, 0.62]
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    plan = candidate(problem, stepper, controls)
    assert len(plan.states) == 1 + 3 + 4  # steps of at most 0.1 s: 3 of 0.0833 s, 4 of 0.0925 s
    verdict = check(problem, plan.controls, plan.states, stepper.substeps, full=stepper.full)
    assert verdict.max_deviation < 1e-9 and verdict.clear_of_obstacles
    whole = [([0.5, 0.0], 0.30000000000000004), ([0.5, 0.2], 0.2)]  # OMPL's durations: as ever
    assert [t for t, _ in schedule(problem, whole)] == [3 * 0.1, 5 * 0.1]


# A U-shaped (non-convex) obstacle: the robot starts inside its notch, facing out of it. Its convex
# hull holds the start, so an NLP keeping the robot clear of the hull is infeasible from the first node.
NOTCH = """
[model]
file = "uni.dcml"

[initial]
x = 2
y = -0.2
theta = 1.5707963267948966

[plan]
planner = "rrt"
time_limit = 40
seed = 1
robot_radius = 0.1

[plan.goal]
x = 2
y = 1.5
tolerance = 0.1

[plan.bounds]
x = [-1, 5]
y = [-2, 2]

[[plan.obstacles]]
polygon = [[1, -1], [3, -1], [3, 0.5], [2.6, 0.5], [2.6, -0.6], [1.4, -0.6], [1.4, 0.5], [1, 0.5]]
"""


def test_a_non_convex_obstacle_is_kept_clear_of_as_itself_not_its_hull(tmp_path):
    """Out of a U-shaped obstacle's notch: the optimizer keeps clear of the polygon's convex pieces
    (before: of its convex hull, which holds the start: IPOPT found the NLP infeasible, the phase
    gave no plan; the benchmark's kink corridor, two non-convex walls, was never optimized)."""
    pytest.importorskip("casadi")
    _, problem = bound(tmp_path, NOTCH)
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    wobbly = [([0.3, 0.2], 1.0), ([0.3, -0.2], 1.0), ([0.5, 0.0], 2.2)]  # slow, out of the notch and up
    plan = candidate(problem, stepper, wobbly)
    assert verified(problem, stepper, plan).passed, "the guess itself is a verified plan"
    price = objective_cost(problem, problem.table.objective)
    found, note = optimizing.optimize(
        problem, stepper, plan, price, lambda c: verified(problem, stepper, c), deadline=time.process_time() + 120
    )
    assert found is not None, note
    assert found[1].passed and found[0].cost < plan.cost, note


def test_a_loaded_machine_does_not_cut_a_seeded_optimization_short(tmp_path, monkeypatch):
    """The optimizer's safety is processor time, as the shortcut's: a wall clock that races ahead (100 s
    gone at every look, a machine at load 12) leaves the NLP and its verified plan as on a quiet one.
    Before, the deadline was wall-clock: the phase was skipped for want of time."""
    pytest.importorskip("casadi")
    _, problem = bound(tmp_path, NOTCH)
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    plan = candidate(problem, stepper, [([0.3, 0.2], 1.0), ([0.3, -0.2], 1.0), ([0.5, 0.0], 2.2)])
    price = objective_cost(problem, problem.table.objective)

    def run() -> tuple:
        return optimizing.optimize(
            problem, stepper, plan, price, lambda c: verified(problem, stepper, c), deadline=time.process_time() + 120
        )

    quiet, _ = run()
    wall = iter(range(0, 10**9, 100))
    monkeypatch.setattr(time, "monotonic", lambda: float(next(wall)))
    loaded, note = run()
    assert quiet is not None and loaded is not None, note
    assert loaded[0].controls == quiet[0].controls and loaded[1].passed


def test_a_polygons_convex_pieces_cover_exactly_the_polygon():
    u_shape = [(1, -1), (3, -1), (3, 0.5), (2.6, 0.5), (2.6, -0.6), (1.4, -0.6), (1.4, 0.5), (1, 0.5)]
    for polygon in (u_shape, u_shape[::-1], [(0, 0), (2, 0), (2, 1), (0, 1)]):
        pieces = optimizing._convex_pieces(polygon)
        for piece in pieces:  # each convex, counter-clockwise
            turns = [
                (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
                for a, b, c in zip(piece, piece[1:] + piece[:1], piece[2:] + piece[:2], strict=True)
            ]
            assert all(t > 0 for t in turns), piece
        assert sum(_area(p) for p in pieces) == pytest.approx(abs(_area(polygon)))
    assert len(optimizing._convex_pieces([(0, 0), (2, 0), (2, 1), (0, 1)])) == 1  # a convex one stays whole


def _area(points) -> float:
    return sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(points, points[1:] + points[:1], strict=True)) / 2


def test_a_later_start_gets_at_most_three_times_the_first_starts_work(tmp_path, monkeypatch):
    """The straight-line start is capped by the plan start's IPOPT iterations and processor time
    (three times, at least MIN_LATER_ITER and MIN_LATER_TIME): in a bug trap its NLP through the wall
    took 2.5–7× as long to prove infeasible, in a parking slot 57×. Before, every start had the
    settings' 1500 iterations and the phase's whole time."""
    pytest.importorskip("casadi")
    _, problem = bound(tmp_path, NOTCH)
    stepper = StatePropagator(problem, margin=solving.MARGIN)
    plan = candidate(problem, stepper, [([0.3, 0.2], 1.0), ([0.3, -0.2], 1.0), ([0.5, 0.0], 2.2)])
    price = objective_cost(problem, problem.table.objective)
    seen: list[tuple[int | None, int, float, float]] = []
    real = optimizing._Builder.solve

    def solve(self, guess, time_left, *args, **kwargs):
        began = time.process_time()
        answer = real(self, guess, time_left, *args, **kwargs)
        seen.append((kwargs.get("max_iter"), self.iterations, time_left, time.process_time() - began))
        return answer

    monkeypatch.setattr(optimizing._Builder, "solve", solve)
    found, note = optimizing.optimize(
        problem, stepper, plan, price, lambda c: verified(problem, stepper, c), deadline=time.process_time() + 120
    )
    assert found is not None, note
    (first_cap, first_iterations, first_left, first_spent), *later = seen
    assert first_cap is None and first_iterations > 0 and first_left > 100 and later, seen
    factor = optimizing.Settings().later_factor
    cap = max(optimizing.MIN_LATER_ITER, round(factor * first_iterations))
    most = max(optimizing.MIN_LATER_TIME, factor * first_spent)
    assert all(c == cap and n <= cap and left <= most + 0.05 for c, n, left, _ in later), seen


def test_the_shortcut_tries_less_when_the_optimizer_follows(tmp_path, monkeypatch):
    """With CasADi the shortcut only trims (the optimizer reaches the same plan: 300 tries cost 40 s
    of processor in the unicycle's bug trap, against the optimizer's 15); without, it has its 300."""
    require_ompl()
    pytest.importorskip("casadi")
    from dcml.planning import run as pipeline
    from dcml.planning import shortcut as shortcutting

    s, problem = bound(tmp_path, AROUND.replace("time_limit = 40", "time_limit = 10"))
    tries: list[int] = []
    real = shortcutting.shortcut

    def counted(*args, **kwargs):
        tries.append(kwargs["tries"])
        return real(*args, **kwargs)

    monkeypatch.setattr(shortcutting, "shortcut", counted)
    monkeypatch.setattr(optimizing, "optimize", lambda *a, **k: (None, "skipped: not under test"))
    planning.plan(problem, figure=s.plot)
    monkeypatch.setattr(pipeline.importlib.util, "find_spec", lambda name: None)
    planning.plan(problem, figure=s.plot)
    assert tries == [pipeline.TRIES_BEFORE_OPTIMIZING, shortcutting.TRIES] and tries[0] < tries[1]
