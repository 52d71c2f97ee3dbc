"""Obstacles, bounds and constraint limits are data (issue 21, step 3): the planner's native checker is
fixed C reading them at run time, the model's library is the simulation engine's own, so one `dcml
plan` builds two libraries (the model's, the checker's) and nothing more for moved or added
obstacles, other bounds, parameters or scenarios of the same model, nor for 100,000 obstacles; the
grid over the obstacles misses none."""

from __future__ import annotations

import math
import os
import random

import numpy as np
import pytest
from dcml.jobs import plan_scenario
from dcml.jobs.plan import load, plan
from dcml.planning import cpp_engine, geometry
from dcml.planning import obstacles as grids
from dcml.planning.propagator import StatePropagator
from dcml.scenario.plan_binding import bind_plan
from dcml.simulation import native, native_build

from .helpers import BART, DRIVE_TEXT, dcml_plan, require_ompl, scenario

#: Who plans under `auto`: the C++ engine where it works (libompl-dev and a C++ compiler), else the wheel.
ENGINE = "cpp" if cpp_engine.unavailable() is None else "native"

pytestmark = pytest.mark.skipif(native.unavailable() is not None, reason="no working C compiler")


@pytest.fixture(autouse=True)
def _ompl():
    require_ompl()


@pytest.fixture
def folder(monkeypatch, tmp_path):
    """A private native cache folder, empty, and no library loaded yet by this process."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(native_build, "_LOADED", {})
    return tmp_path / "cache" / "dcml" / "native"


def libraries(folder) -> set[str]:
    """The native libraries in the cache folder but the cpp engine's (one for every model, built once)."""
    engine = {f"dcml-{cpp_engine.library().key}.so"} if ENGINE == "cpp" else set()
    return {p.name for p in folder.glob("dcml-*.so")} - engine


def edit(old: str, new: str, text: str = DRIVE_TEXT) -> str:
    assert old in text
    return text.replace(old, new, 1)


QUICK = edit("time_limit = 2", "time_limit = 0.5")
PILLAR = "circle = [0.9, 0.8, 0.2]"


def test_one_plan_builds_two_libraries_and_a_changed_scenario_none(tmp_path):
    """`dcml plan` in a new process with an empty cache: the model's library (which the check's
    simulation takes too) and the checker's. Another process planning the scenario with the pillar
    moved, another obstacle of each kind, other bounds and another parameter value finds both."""
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")}
    folder = tmp_path / "cache" / "dcml" / "native"
    done = dcml_plan("--scenario", str(scenario(tmp_path, QUICK, "a.toml")), "--format", "json", env=env)
    assert done.returncode in (0, 1), done.stderr
    built = libraries(folder)
    assert len(built) == 2, built
    changed = edit(PILLAR, "circle = [0.95, 0.75, 0.25]", QUICK).replace("x = [0, 2]", "x = [0, 2.2]")
    changed += "\n[[plan.obstacles]]\nbox = [1.9, 0.6, 2.1, 0.9]\n"
    changed += "\n[[plan.obstacles]]\npolygon = [[0, 1], [0.2, 1], [0.1, 0.8]]\n"
    changed += "\n[params]\nL = 0.2\n"
    done = dcml_plan("--scenario", str(scenario(tmp_path, changed, "b.toml")), "--format", "json", env=env)
    assert done.returncode in (0, 1), done.stderr
    assert libraries(folder) == built


def test_moving_or_adding_obstacles_or_planning_another_scenario_builds_nothing(folder, tmp_path):
    first = plan_scenario(scenario(tmp_path, QUICK, "a.toml"), time_limit=0.3)
    assert first.engine == ENGINE
    built = libraries(folder)
    assert len(built) == 2, built  # the model's and the checker's: the check simulated with the model's
    variants = [
        edit(PILLAR, "circle = [0.95, 0.8, 0.2]", QUICK),  # moved by 5 cm
        QUICK + "\n[[plan.obstacles]]\ncircle = [1.5, 0.9, 0.05]\n",  # one more
        edit("robot_radius = 0.1", "robot_radius = 0.05", QUICK).replace("y = [0, 1]", "y = [0, 1.2]"),
        edit("tolerance = 0.2", "tolerance = 0.25", QUICK) + "\n[params]\nL = 0.3\n",
    ]
    for i, text in enumerate(variants):
        result = plan_scenario(scenario(tmp_path, text, f"{i}.toml"), time_limit=0.3)
        assert result.engine == ENGINE
        assert libraries(folder) == built, i


def test_constraints_build_once_per_text_and_their_limits_are_data(folder, tmp_path):
    """A constraint reading a parameter: its limits and the parameter's value are data (and judged as
    `PlanningProblem.valid` judges them); only another expression builds, and only the checker."""
    constraint = '\n[[plan.constraints]]\nexpr = "x + y * L"\nmax = 1.5\n'
    StatePropagator(_problem(scenario(tmp_path, QUICK + constraint, "a.toml")), "native")
    built = libraries(folder)
    assert len(built) == 2, built
    rng = random.Random(2)
    for i, text in enumerate(
        [QUICK + constraint.replace("max = 1.5", "max = 1.2"), QUICK + constraint + "[params]\nL = 0.9\n"]
    ):
        problem = _problem(scenario(tmp_path, text, f"{i}.toml"))
        stepper = StatePropagator(problem, "native")
        assert libraries(folder) == built, i
        verdicts = set()
        for _ in range(300):
            z = [rng.uniform(low, high) for low, high in problem.state_bounds]
            expected = problem.broken(stepper.full(z)) is None
            assert stepper.allowed(z) == (problem.valid(stepper.full(z)) is None), z
            verdicts.add(expected)
        assert verdicts == {True, False}, i  # the constraint binds somewhere
    StatePropagator(_problem(scenario(tmp_path, QUICK + constraint.replace("x + y", "x - y"), "other.toml")), "native")
    assert len(libraries(folder) - built) == 1  # another constraint text: the checker's library only


def _problem(path):
    s, model = load(path)
    return bind_plan(s, model)


def band(count: int) -> str:
    """DRIVE's scenario with `count` small circles filling the band y ≥ 0.6 (the lower band is free)."""
    columns = max(1, int(math.sqrt(count * 5)))
    rows = math.ceil(count / columns)
    places = [(2 * (k % columns + 0.5) / columns, 0.6 + 0.4 * (k // columns + 0.5) / rows) for k in range(count)]
    circles = [f"[[plan.obstacles]]\ncircle = [{x:.6f}, {y:.6f}, 0.001]\n" for x, y in places]
    return edit(f"[[plan.obstacles]]\n{PILLAR}\n", "\n".join(circles))


def test_100000_obstacles_plan_without_a_new_build(folder, tmp_path):
    plan_scenario(scenario(tmp_path, QUICK, "a.toml"), time_limit=0.3)
    built = libraries(folder)
    s, model = load(scenario(tmp_path, edit("time_limit = 2", "time_limit = 10", band(100_000)), "band.toml"))
    result = plan(s, model)
    assert libraries(folder) == built
    assert result.engine == ENGINE and result.solved, result.summary()
    assert result.check.passed and result.check.clear_of_obstacles


def obstacle_field(rng: random.Random, count: int) -> str:
    """`count` obstacles of every kind and size over DRIVE's room (a few large ones among them)."""
    parts = []
    for k in range(count):
        x, y = rng.uniform(-0.2, 2.2), rng.uniform(-0.2, 1.2)
        size = rng.choice([0.002, 0.01, 0.03]) if k % 50 else rng.uniform(0.1, 0.6)
        kind = k % 3
        if kind == 0:
            parts.append(f"circle = [{x}, {y}, {size}]")
        elif kind == 1:
            parts.append(f"box = [{x}, {y}, {x + size * rng.uniform(0.2, 2)}, {y + size * rng.uniform(0.2, 2)}]")
        else:
            angles = sorted(rng.uniform(0, 2 * math.pi) for _ in range(rng.randint(3, 7)))
            corners = ", ".join(f"[{x + size * math.cos(a)}, {y + size * math.sin(a)}]" for a in angles)
            parts.append(f"polygon = [{corners}]")
    return "".join(f"\n[[plan.obstacles]]\n{p}\n" for p in parts)


def test_the_compiled_rules_agree_with_problem_valid_on_a_grid_of_3000_obstacles(tmp_path):
    """The native checker's grid and `PlanningProblem.valid`'s judge alike, and as the plain rule over every
    obstacle does (the grid misses none), at random states and at states a hair inside or outside
    an obstacle's reach."""
    rng = random.Random(5)
    text = edit("robot_radius = 0.1", "robot_radius = 0.02", DRIVE_TEXT).replace(
        f"[[plan.obstacles]]\n{PILLAR}\n", obstacle_field(rng, 3000)
    )
    for old, new in [  # the start and the goal away from the obstacles
        ("x = 0.2\ny = 0.2\ntheta = 0", "x = -5\ny = -5\ntheta = 0"),
        ("x = 1.5\ny = 0.2\ntolerance", "x = -4\ny = -5\ntolerance"),
        ("x = [0, 2]\ny = [0, 1]", "x = [-6, 3]\ny = [-6, 2]"),
    ]:
        text = edit(old, new, text)
    problem = _problem(scenario(tmp_path, text))
    assert len(problem.obstacle_index.cell_key) > 100  # cells, not one
    stepper = StatePropagator(problem, "native")
    radius = problem.table.robot_radius
    states = [[rng.uniform(-0.3, 2.3), rng.uniform(-0.3, 1.3), 0.0] for _ in range(3000)]
    for cx, cy, reach in rng.sample(problem.reaches_of, 1000):  # a hair inside or outside a bounding circle
        angle, edge = rng.uniform(0, 2 * math.pi), reach + radius + rng.choice([-1e-9, 1e-9])
        states.append([cx + edge * math.cos(angle), cy + edge * math.sin(angle), 0.0])
    shapes = problem.table.obstacles
    centres = np.array(problem.reaches_of)
    verdicts = set()
    for z in states:
        y = stepper.full(z)
        expected = problem.valid(y) is None
        # the plain rule over every obstacle (no bounds or constraints here); the bounding circles
        # (widened a little) only spare the exact distance of the far ones
        near = np.flatnonzero(np.hypot(y[0] - centres[:, 0], y[1] - centres[:, 1]) <= centres[:, 2] + radius + 1e-6)
        plain = all(geometry.distance(shapes[k].kind, shapes[k].data, y[0], y[1]) > radius for k in near)
        assert stepper.allowed(z) == expected == plain, z
        verdicts.add(expected)
    assert verdicts == {True, False}


def test_the_grid_lists_every_obstacle_a_disc_may_touch_even_when_huge_ones_overlap():
    """Huge boxes over many small circles sit on a level of large cells (a few entries each); `near`
    still lists every obstacle whose bounding circle a disc reaches."""
    rng = random.Random(11)
    kinds, data, reaches = [], [], []
    for k in range(2000):
        x, y = rng.uniform(0, 100), rng.uniform(0, 100)
        kind = "box" if k % 10 == 0 else "circle"
        shape = (x - 60, y - 60, x + 60, y + 60) if kind == "box" else (x, y, rng.uniform(0.01, 0.5))
        kinds.append(kind)
        data.append(shape)
        reaches.append(geometry.bounding_circle(kind, shape))
    grid = grids.index(kinds, data, reaches, 0.3)
    assert len(grid.levels) > 1 and len(grid.cell_items) <= 4 * 2000
    for _ in range(500):
        px, py, r = rng.uniform(-10, 110), rng.uniform(-10, 110), rng.choice([0.0, 0.3, 2.0])
        wanted = [k for k, (cx, cy, reach) in enumerate(reaches) if math.hypot(px - cx, py - cy) <= reach + r]
        found = set(grid.near([(px, py)], r))
        assert set(wanted) <= found
    assert grid.near([(math.nan, 1.0), (math.inf, 0.0)], 1.0) == []


def test_one_plan_binds_the_parameters_once(monkeypatch, tmp_path):
    """The scenario's start (BART's algebraic configurations), the propagator and the check's
    simulation take one compiled model for the parameter values (three compilations before)."""
    from dcml import numeric

    compiled = []
    original = numeric.compile

    def counted(*args, **kwargs):
        compiled.append(args)
        return original(*args, **kwargs)

    monkeypatch.setattr(numeric, "compile", counted)
    text = BART.read_text(encoding="utf-8")
    text += "\n[params]\ntt_steer_offset = 0.0512345\n"  # values no other test compiled
    result = plan_scenario(scenario(tmp_path, text), time_limit=0.5)
    assert result.controls, "no path: the check simulated nothing"
    assert len(compiled) == 1
