"""The cost of a plan (`dcml.planning.cost`) against values computed by hand, and the times of a
plan's steps (`dcml.planning.timing`): a planner's whole steps as ever, any other duration as it is."""

from __future__ import annotations

import math

import pytest
from dcml.planning import cost, timing

CONTROLS = [([1.0, 2.0], 0.5), ([0.0, -1.0], 1.5), ([3.0, 0.0], 0.25)]


def test_duration_and_effort_by_hand():
    assert cost.duration(CONTROLS) == 2.25
    # ∫‖u‖² dt = (1 + 4)·0.5 + (0 + 1)·1.5 + (9 + 0)·0.25
    assert cost.effort(CONTROLS) == pytest.approx(2.5 + 1.5 + 2.25, abs=1e-15)
    assert cost.duration([]) == 0 and cost.effort([]) == 0


def test_length_in_the_plane_by_hand():
    path = [[0.0, 0.0, 9.0], [3.0, 4.0, -9.0], [3.0, 5.0, 1.0]]
    assert cost.length(path, (0, 1)) == pytest.approx(5.0 + 1.0, abs=1e-15)
    assert cost.length(path, (1, 0)) == pytest.approx(6.0, abs=1e-15)
    assert math.isnan(cost.length(path, None))

    def periodic(i, a, b):  # x on a circle of period 2π: 3.1 → -3.1 is 0.083, not 6.2
        return math.remainder(b - a, 2 * math.pi) if i == 0 else b - a

    seam = [[3.1, 0.0], [-3.1, 0.0]]
    assert cost.length(seam, (0, 1), periodic) == pytest.approx(2 * math.pi - 6.2, abs=1e-12)


def test_a_weighted_objective_sums_its_terms():
    path = [[0.0, 0.0], [3.0, 4.0]]
    terms = cost.terms(CONTROLS, path, (0, 1))
    assert terms == {"time": 2.25, "length": 5.0, "effort": pytest.approx(6.25)}
    assert cost.cost({"time": 1.0}, CONTROLS, path, (0, 1)) == 2.25
    assert cost.cost({"time": 1.0, "effort": 0.1}, CONTROLS, path, (0, 1)) == pytest.approx(2.25 + 0.625)
    assert cost.cost({"length": 2.0, "time": 0.0}, CONTROLS, path, None) != 0  # nan: no plane, no length
    assert cost.cost({"time": 1.0, "length": 0.0}, CONTROLS, path, None) == 2.25  # a zero weight is left out


def test_whole_steps_keep_their_times_and_any_duration_is_kept_as_it_is():
    step = 0.1
    planner = [([1.0], 3 * step), ([2.0], 2 * 0.1)]  # OMPL's durations: steps × step
    assert timing.ends(planner, step) == [3 * step, 5 * step]
    assert timing.step_times(planner, step) == [k * step for k in range(6)]
    assert timing.sample_times(planner, step, 4) == [min(5 * step, k * step / 4) for k in range(21)]
    optimized = [([1.0], 0.25), ([2.0], 0.05)]
    assert timing.ends(optimized, step) == [0.25, 0.3]
    assert [timing.pieces(d, step) for _, d in optimized] == [3, 1]  # steps of at most `step`
    assert timing.step_times(optimized, step) == pytest.approx([0, 0.25 / 3, 0.5 / 3, 0.25, 0.3], abs=1e-15)
    samples = timing.sample_times(optimized, step, 2)
    assert len(samples) == 4 * 2 + 1 and samples[-1] == 0.3 and samples[2] == pytest.approx(0.25 / 3)
