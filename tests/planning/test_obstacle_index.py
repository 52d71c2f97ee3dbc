"""The obstacles' index (a hashed grid of levels, `dcml.planning.obstacles`) under the layouts that
defeat a uniform grid — 100,000 clustered with one far outlier, huge overlapping obstacles, all on
one point, a long line: the native checker, `PlanningProblem.valid` and the plain rule over every obstacle
agree on many random states, and a check judges only obstacles near the disc (counted by the
checker's `examined`), however far the farthest one lies."""

from __future__ import annotations

import ctypes
import dataclasses
import math
import random

import numpy as np
import pytest
from dcml.jobs.plan import load
from dcml.planning import geometry
from dcml.planning.propagator import StatePropagator
from dcml.planning.request import Obstacle
from dcml.scenario.plan_binding import bind_plan
from dcml.simulation import native

from .helpers import DRIVE_TEXT, require_ompl, scenario

pytestmark = pytest.mark.skipif(native.unavailable() is not None, reason="no working C compiler")

N = 100_000
RADIUS = 0.02


@pytest.fixture(autouse=True)
def _ompl():
    require_ompl()


def _outlier(rng: random.Random) -> list[Obstacle]:
    """All but one in a half-metre square, one 1e9 m away (the coordinates' limit)."""
    near = [Obstacle("circle", (rng.uniform(1, 1.5), rng.uniform(1, 1.5), 0.001), "") for _ in range(N - 1)]
    return [*near, Obstacle("circle", (9e8, -9e8, 1.0), "")]


def _huge(rng: random.Random) -> list[Obstacle]:
    """300 boxes up to 4 m wide overlapping one another over a 3 m square, small circles around it."""
    big = []
    for _ in range(300):
        x, y, w, h = rng.uniform(0, 3), rng.uniform(0, 3), rng.uniform(0.5, 4), rng.uniform(0.01, 4)
        big.append(Obstacle("box", (x - w / 2, y - h / 2, x + w / 2, y + h / 2), ""))
    small = [
        Obstacle("circle", (rng.uniform(-30, 30), rng.uniform(-30, 30), rng.uniform(0.001, 0.05)), "")
        for _ in range(N - 300)
    ]
    return big + small


def _one_point(rng: random.Random) -> list[Obstacle]:
    """Every obstacle on one point: circles round it of every size, and boxes and triangles at it
    (20,000: each check near them judges thousands, all of them near)."""
    found = []
    for k in range(N // 5):
        size = rng.choice([1e-4, 0.01, 0.3])
        if k % 3 == 0:
            found.append(Obstacle("circle", (1.0, 1.0, size), ""))
        elif k % 3 == 1:
            found.append(Obstacle("box", (1.0, 1.0, 1.0 + size, 1.0 + size), ""))
        else:
            found.append(Obstacle("polygon", ((1.0, 1.0), (1.0 + size, 1.0), (1.0, 1.0 + size)), ""))
    return found


def _line(rng: random.Random) -> list[Obstacle]:
    """A line 2 km long, a circle every 2 cm."""
    return [
        Obstacle("circle", (-1000 + 2000 * k / N, 0.5 + 1e-4 * k / N, rng.uniform(0.001, 0.02)), "") for k in range(N)
    ]


LAYOUTS = {"outlier": _outlier, "huge": _huge, "one point": _one_point, "line": _line}


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    s, model = load(scenario(tmp_path_factory.mktemp("index"), DRIVE_TEXT))
    return bind_plan(s, model)


def _states(rng: random.Random, problem, count: int) -> list[list[float]]:
    """Near random obstacles (within their reach and some), on their bounding circle's edge a hair
    inside or outside, and anywhere around them."""
    reaches, radius = problem.reaches_of, problem.table.robot_radius
    states = []
    for k in range(count):
        cx, cy, reach = reaches[rng.randrange(len(reaches) - 1)]  # the outlier (last) aside
        angle = rng.uniform(0, 2 * math.pi)
        if k % 3 == 0:
            distance = rng.uniform(0, 1.5 * (reach + radius) + 0.05)
        elif k % 3 == 1:
            distance = reach + radius + rng.choice([-1e-9, 1e-9])
        else:
            cx, cy, distance = 1.0, 1.0, rng.uniform(0, 5)
        states.append([cx + distance * math.cos(angle), cy + distance * math.sin(angle), 0.0])
    return states


def _plain(problem, y, radius: float, centres: np.ndarray) -> bool:
    """The rule over every obstacle (the bounding circles, widened, only spare the exact distances of far ones)."""
    shapes = problem.table.obstacles
    near = np.flatnonzero(np.hypot(y[0] - centres[:, 0], y[1] - centres[:, 1]) <= centres[:, 2] + radius + 1e-6)
    return all(geometry.distance(shapes[k].kind, shapes[k].data, y[0], y[1]) > radius for k in near)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_the_index_agrees_with_the_plain_rule_and_judges_only_near_obstacles(base, layout):
    rng = random.Random(list(LAYOUTS).index(layout))
    table = dataclasses.replace(base.table, obstacles=tuple(LAYOUTS[layout](rng)), robot_radius=RADIUS)
    problem = dataclasses.replace(base, table=table)
    index, centres = problem.obstacle_index, np.array(problem.reaches_of)
    counted, verdicts, most = ctypes.c_int64(0), set(), 0
    for margin in (0.0, 0.3):  # 0.3: the disc's box covers more cells than a level has (the level's cells are scanned)
        stepper = StatePropagator(problem, "native", margin=margin)
        stepper._rules.contents.examined = ctypes.addressof(counted)  # the checker's counter (a test's hook)
        radius = RADIUS + margin
        for z in _states(rng, problem, 600 if margin == 0 else 100):
            y = stepper.full(z)
            counted.value = 0
            allowed = stepper.allowed(z)
            expected = problem.valid(y, margin) is None
            assert allowed == expected == _plain(problem, y, radius, centres), (layout, margin, z)
            verdicts.add(allowed)
            candidates = np.array(index.near([(y[0], y[1])], radius), dtype=np.int64)
            if allowed:  # no early exit: the checker judged each candidate once, as many as Python found
                assert counted.value == len(candidates), z
            # each candidate is near: in a cell the disc's box covers, on a level of cells at most
            # twice as wide as its box, or level 0's (half the robot's radius)
            cx, cy, reach = centres[candidates].T
            near = math.sqrt(2) * (radius + reach + np.maximum(RADIUS / 2, 4.0001 * reach)) + 1e-6
            assert np.all(np.hypot(y[0] - cx, y[1] - cy) <= near), (layout, z)
            if margin == 0 and allowed:
                most = max(most, counted.value)
    assert verdicts == {True, False}
    if layout in ("outlier", "line"):  # the far outlier and the line's length cost nothing
        assert most <= 200, most


def test_the_index_stores_a_few_entries_an_obstacle_and_only_occupied_cells(base):
    """However the obstacles lie, at most 4 entries each (their box is at most one cell wide on their
    level) and no empty cell: the index's size follows the obstacles, not their spread."""
    rng = random.Random(3)
    for layout in LAYOUTS.values():
        shapes = layout(rng)
        problem = dataclasses.replace(base, table=dataclasses.replace(base.table, obstacles=tuple(shapes)))
        index = problem.obstacle_index
        assert len(index.cell_items) <= 4 * len(shapes)
        assert np.all(np.diff(index.cell_start) > 0)
        assert len(index.bucket_cells) == len(index.cell_key)


def test_a_point_far_beyond_the_cells_finds_nothing_and_raises_nothing():
    """A robot of radius 0 makes level 0's cells tiny (a 2**-50 of the spread); a state at 1e300 is
    then an infinite number of cells away, found clear, not an OverflowError."""
    from dcml.planning import obstacles

    kinds, data = ["circle", "box"], [(0.0, 0.0, 1e-3), (1.0, 1.0, 2.0, 2.0)]
    reaches = [geometry.bounding_circle(k, d) for k, d in zip(kinds, data, strict=True)]
    index = obstacles.index(kinds, data, reaches, 0.0)
    for point in [(1e300, 0.0), (-1e300, 1e300), (0.0, -1e308), (math.nan, 0.0)]:
        assert index.candidates(*point, 0.0) == set()  # the search itself (`near` gives a few obstacles all)
    assert 0 in index.candidates(0.0, 0.0, 0.0)


def test_a_few_obstacles_are_all_judged():
    """Up to SCAN_BELOW obstacles `near` gives every one (in index order, so the first touching one
    is the one the search would find); beyond, only those the search finds."""
    from dcml.planning import obstacles

    def made(count: int):
        kinds, data = ["circle"] * count, [(float(k), 0.0, 0.1) for k in range(count)]
        reaches = [geometry.bounding_circle(k, d) for k, d in zip(kinds, data, strict=True)]
        return obstacles.index(kinds, data, reaches, 0.05)

    few, many = made(obstacles.SCAN_BELOW), made(obstacles.SCAN_BELOW + 1)
    assert few.near([(0.0, 50.0)], 0.05) == list(range(obstacles.SCAN_BELOW))
    assert many.near([(0.0, 50.0)], 0.05) == []
    assert many.near([(3.0, 0.0)], 0.05) == [3]
