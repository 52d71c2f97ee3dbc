"""OMPL's Syclop planners (`syclop-rrt`, `syclop-est`) on the C++ engine: a grid over the workspace's
x and y leads the tree out of a trap, and their plans pass the independent check; the Python wheel
refuses them in one line naming the C++ engine; their names through `dcml plan --planner` and the
scenario's `[plan] planner`."""

from __future__ import annotations

import json

import pytest
from dcml import planning
from dcml.planning import PlanError, cpp_engine
from dcml.planning.planners import CPP_ONLY

from .helpers import BART, DRIVE_TEXT, bind, dcml_plan, edit, require_cpp, require_ompl, scenario

#: A unicycle (1 m/s) in a cup open to the left, facing its back wall; the goal behind the wall.
TRAP = """
[model]
file = "unicycle.dcml"

[initial]
x = 1.3
y = 1.0
theta = 0

[plan]
planner = "syclop-rrt"
time_limit = 60
robot_radius = 0.08
optimize = false
workspace = [0, 0, 3, 2]

[plan.goal]
x = 2.4
y = 1.0
tolerance = 0.15

[plan.bounds]
x = [0, 3]
y = [0, 2]

[[plan.obstacles]]
box = [1.6, 0.5, 1.7, 1.5]

[[plan.obstacles]]
box = [0.8, 1.4, 1.7, 1.5]

[[plan.obstacles]]
box = [0.8, 0.5, 1.7, 0.6]
"""


def plan(folder, text, **options) -> planning.PlanResult:
    s, problem = bind(folder, text)
    return planning.plan(problem, figure=s.plot, **options)


@pytest.mark.parametrize("planner", CPP_ONLY)
def test_syclop_leads_the_tree_out_of_a_trap_and_the_plan_passes_the_check(tmp_path, planner):
    require_cpp()
    result = plan(tmp_path, TRAP, planner=planner, engine="cpp", seed=2)
    assert result.engine == "cpp" and result.planner == planner
    assert result.exact and result.check.passed and result.solved, result.summary()
    assert result.solved_by == "planner"
    assert result.path[-1][0] > 1.7  # behind the back wall: out of the cup
    again = plan(tmp_path, TRAP, planner=planner, engine="cpp", seed=2)
    assert again.path == result.path and again.propagations == result.propagations  # the seed repeats it


def test_syclop_grids_the_workspace_else_the_bounds_of_the_robots_x_and_y(tmp_path):
    require_cpp()
    from dcml.planning.propagator import StatePropagator

    _, problem = bind(tmp_path, TRAP)
    data, keep = cpp_engine.problem_data(problem, StatePropagator(problem, "native"), "syclop-est")
    assert (data.plane_x, data.plane_y) == (0, 1) and data.grid == cpp_engine.SYCLOP_GRID
    assert (data.area_x0, data.area_y0, data.area_x1, data.area_y1) == (0, 0, 3, 2)
    _, problem = bind(tmp_path, edit(TRAP, "workspace = [0, 0, 3, 2]\n", "", "x = [0, 3]", "x = [0.5, 2.8]"))
    data, keep = cpp_engine.problem_data(problem, StatePropagator(problem, "native"), "syclop-rrt")
    assert (data.area_x0, data.area_y0, data.area_x1, data.area_y1) == (0.5, 0, 2.8, 2)
    del keep


def test_syclop_needs_a_goal_it_can_sample(tmp_path):
    """BART's goal is its body's centre, an algebraic configuration: Syclop cannot sample its region."""
    require_cpp()
    with pytest.raises(PlanError, match=r"planner `syclop-rrt` leads its tree to a goal region it samples.*rrt"):
        plan(BART, None, planner="syclop-rrt", engine="cpp", time_limit=1)


def test_the_wheel_refuses_syclop_naming_the_cpp_engine(tmp_path):
    require_ompl()
    with pytest.raises(PlanError) as caught:
        plan(tmp_path, TRAP, planner="syclop-est", engine="native", time_limit=1)
    assert caught.value.message == (
        'planner `syclop-est` plans only on the C++ engine: write engine = "cpp" in [plan] (or --engine cpp)'
    )
    path = scenario(tmp_path, TRAP)
    result = dcml_plan("--scenario", str(path), "--engine", "native")
    assert result.returncode != 0 and "Traceback" not in result.stderr
    assert 'planner `syclop-rrt` plans only on the C++ engine: write engine = "cpp"' in result.stderr


@pytest.mark.parametrize("planner", CPP_ONLY)
def test_dcml_plan_takes_the_syclop_planners_by_option_and_by_scenario(tmp_path, planner):
    require_cpp()
    _, problem = bind(tmp_path, edit(TRAP, 'planner = "syclop-rrt"', f'planner = "{planner}"'))
    assert problem.table.planner == planner
    path = scenario(tmp_path, DRIVE_TEXT.replace("[plan]\n", "[plan]\noptimize = false\n"))
    options = ("--engine", "cpp", "--planner", planner, "--seed", "3", "--format", "json")
    result = dcml_plan("--scenario", str(path), *options)
    assert result.returncode == 0, result.stderr
    found = json.loads(result.stdout)
    assert found["planner"] == planner and found["engine"] == "cpp"
    assert found["solved"] == (found["exact"] and found["check"]["passed"])


def test_syclop_takes_no_goal_bias(tmp_path):
    require_cpp()
    text = TRAP.replace("[plan]\n", "[plan]\ngoal_bias = 0.1\n")
    with pytest.raises(PlanError, match=r"planner `syclop-rrt` takes no goal bias; leave plan.goal_bias out"):
        plan(tmp_path, text, engine="cpp", seed=2)
    result = plan(tmp_path, text.replace('planner = "syclop-rrt"', 'planner = "rrt"'), planner="syclop-est", seed=2)
    assert result.note is not None and "planner `syclop-est` has no goal bias" in result.note


def test_the_default_is_syclop_rrt_where_it_plans_else_rrt(tmp_path):
    """A scenario without a planner: Syclop-RRT on the C++ engine (chosen on the planning benchmark);
    RRT where Syclop cannot plan — a goal it cannot sample (BART's body centre), a goal bias."""
    require_cpp()
    from dcml.planning.run import default_planner

    text = TRAP.replace('planner = "syclop-rrt"\n', "")
    assert bind(tmp_path, text)[1].table.planner is None
    result = plan(tmp_path, text, engine="cpp", seed=2)
    assert result.planner == "syclop-rrt" and result.solved, result.summary()
    assert default_planner(bind(tmp_path, text)[1], in_cpp=False) == "rrt"  # the wheel
    biased = bind(tmp_path, text.replace("[plan]\n", "[plan]\ngoal_bias = 0.1\n"))[1]
    assert default_planner(biased, in_cpp=True) == "rrt"
    bart = bind(BART, None)[1]
    assert default_planner(bart, in_cpp=True) == "rrt"
