"""Monte Carlo of a tracking law (`dcml.control.montecarlo`, the `[uncertainty]` table, the job):
draws, the nominal run, closed loop against open loop, the delay, collisions, the fan plot."""

from __future__ import annotations

import itertools
import json
from dataclasses import replace

import numpy as np
import pytest
from dcml import scenario as scenarios
from dcml.control.montecarlo import robustness
from dcml.control.uncertainty import draw
from dcml.jobs.job_errors import InputError
from dcml.jobs.robustness import robustness_study, scenario_law
from dcml.scenario.plan_binding import bind_plan
from dcml.scenario.uncertainty_table import bind
from dcml.simulation import native, propagate

from .straight_line import LINE_PLAN, MODEL_FILE, R, line_law, model

HAS_CC = native.unavailable() is None
ENGINES = ["numpy", pytest.param("native", marks=pytest.mark.skipif(not HAS_CC, reason="no working C compiler"))]

START = "[initial]\nx = 0\ny = 0\ntheta = 0\n"


def scenario(tmp_path, text: str):
    path = tmp_path / "study.toml"
    path.write_text(f'[model]\nfile = "{MODEL_FILE.as_posix()}"\n{START}{text}', encoding="utf-8")
    return scenarios.read(path)


def study(tmp_path, text: str, law, *, plan: bool = True, engine: str = "auto"):
    s = scenario(tmp_path, text + (LINE_PLAN if plan else ""))
    m = model()
    problem = bind_plan(s, m) if plan else None
    return robustness(m, law, bind(s, m), problem=problem, engine=engine)


# -- draws ------------------------------------------------------------------------------------------
def test_draws_are_reproducible_by_seed_and_redrawn_inside_the_limits(tmp_path):
    """r = 0.033 in [0.01, 0.3] with a standard deviation of 50 %: about 8 % of normal draws fall
    below 0.01; they are redrawn (none piles up at the limit, as clipping would), and a uniform
    interval reaching past L's limit [0.05, 1] is drawn on its part inside."""
    text = """[uncertainty]
runs = 4000
seed = 7
[uncertainty.params]
r = { normal = 0.5, relative = true }
L = { uniform = [0.02, 0.1] }
[uncertainty.initial]
theta = { normal = 10 }
y = { uniform = [-0.1, 0.1] }
[uncertainty.noise]
u_r = 0.2
"""
    m = model()
    u = bind(scenario(tmp_path, text), m)
    start = np.zeros(3)
    a, b = draw(u, start), draw(u, start)

    def noise(draws, steps: int = 30):
        return np.stack(list(itertools.islice(draws.noise(), steps)), axis=1)

    for name in ("params", "starts"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(noise(a), noise(b))
    np.testing.assert_array_equal(noise(a), noise(a))  # each loop sees the same noise again
    other = draw(bind(scenario(tmp_path, text.replace("seed = 7", "seed = 8")), m), start)
    assert not np.any(other.params == a.params)
    L, r = a.params[:, 0], a.params[:, 1]
    assert r.min() > 0.01 and r.max() <= 0.3 and not np.any(r == 0.01)
    assert abs(np.median(r) - 0.033) < 0.002  # the shape kept: centred on the nominal
    assert 0.05 <= L.min() < 0.052 and 0.098 < L.max() <= 0.1  # uniform over [0.05, 0.1]
    theta = a.starts[:, 2]
    assert theta.min() >= -np.pi and theta.max() < np.pi and theta.std() > 1.5  # wrapped, not redrawn
    assert np.abs(a.starts[:, 1]).max() <= 0.1 and np.all(a.starts[:, 0] == 0)
    steps = noise(a)
    assert steps.shape == (4000, 30, 2) and np.all(steps[:, :, 0] == 0)
    assert abs(steps[:, :, 1].std() - 0.2) < 0.005
    # noise on another action leaves the parameter and start draws as they were (one stream each)
    louder = draw(bind(scenario(tmp_path, text + "u_l = 0.5\n"), m), start)
    np.testing.assert_array_equal(louder.params, a.params)
    np.testing.assert_array_equal(louder.starts, a.starts)


# -- the nominal run ----------------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ENGINES)
def test_without_uncertainty_the_open_loop_retraces_the_reference_exactly(tmp_path, engine):
    law = line_law(engine=engine)
    result = study(tmp_path, "[uncertainty]\nruns = 5\n", law, engine=engine)
    assert [loop.name for loop in result.loops] == ["open loop", "closed loop"]
    one = propagate(model(), np.zeros((1, 3)), law.u_ref[None], law.dt, law.steps, trajectory=True, engine=engine)
    for loop in result.loops:  # closed too: its error is zero, so its actions are the reference's
        assert loop.success_share == 1.0
        for path in loop.paths:
            np.testing.assert_array_equal(path, one[0][:, :2])
        assert np.all(loop.error.worst == 0) and np.all(loop.position.worst == 0)


# -- closed loop against open loop --------------------------------------------------------------------
UNCERTAIN = """[uncertainty]
runs = 400
seed = 1
[uncertainty.params]
r = { uniform = [0.97, 1.03], relative = true }
[uncertainty.initial]
theta = { normal = 0.02 }
"""


@pytest.mark.parametrize("engine", ENGINES)
def test_the_closed_loop_reaches_the_goal_where_the_open_loop_misses_it(tmp_path, engine):
    """±3 % wheel radius and 0.02 rad of heading at the start: over 2 m the open loop ends up to
    6 cm long or short and 4 cm aside (the goal's tolerance is 5 cm); the LQR corrects both."""
    result = study(tmp_path, UNCERTAIN, line_law(engine=engine), engine=engine)
    opened, closed = result.loop("open loop"), result.loop("closed loop")
    assert opened.success_share < 0.6
    assert closed.success_share == 1.0
    assert set(opened.summary()["failures"]) == {"missed the goal region"}
    assert closed.position.p95[-1] < 0.2 * opened.position.p95[-1]
    assert closed.error.summary()["final"]["worst"] < opened.error.summary()["final"]["mean"]
    json.dumps(result.summary())  # plain data for JSON


def test_a_delay_makes_tracking_worse_step_by_step(tmp_path):
    """The same runs with the law's action arriving 0, 1, 2, 4 and 8 steps late."""
    text = "[uncertainty]\nruns = 200\nseed = 3\ndelay = {}\n[uncertainty.initial]\ny = {{ normal = 0.05 }}\n"
    mean_error = []
    for delay in (0, 1, 2, 4, 8):
        result = study(tmp_path, text.format(delay), line_law(), plan=False)
        assert result.delay == delay
        mean_error.append(float(result.loop("closed loop").error.mean.mean()))
    assert mean_error == sorted(mean_error) and len(set(mean_error)) == 5, mean_error


# -- collisions ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ENGINES)
def test_a_run_through_an_obstacle_fails_and_one_that_passes_close_succeeds(tmp_path, engine):
    law = line_law(engine=engine)
    blocked = study(
        tmp_path, "[uncertainty]\nruns = 3\n[[plan.obstacles]]\ncircle = [1.0, 0.0, 0.1]\n", law, engine=engine
    )
    for loop in blocked.loops:
        assert not loop.success.any() and set(loop.failure) == {2}
        # the disc (radius 0.04) touches the circle when x reaches 0.86: at step 43 (0.02 m a step)
        assert set(loop.failure_step) == {43}
        assert loop.summary()["failures"] == {"collision": 3}
    # 1 cm clear of the path's disc: the clearance rule cannot clear a whole 2 cm step next to it, the
    # step integrated again in pieces can
    near = study(
        tmp_path, "[uncertainty]\nruns = 3\n[[plan.obstacles]]\ncircle = [1.0, 0.15, 0.1]\n", law, engine=engine
    )
    assert all(loop.success.all() for loop in near.loops)


# -- the job ---------------------------------------------------------------------------------------------
def test_the_job_runs_a_scenario_with_a_law_or_its_own_open_loop_and_draws_the_fan(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(
        f'[model]\nfile = "{MODEL_FILE.as_posix()}"\n{START}{UNCERTAIN}{LINE_PLAN}'
        f"[actions]\nu_l = {0.2 / R}\nu_r = {0.2 / R}\n[simulation]\nt_end = 10\ndt = 0.1\n",
        encoding="utf-8",
    )
    plot = tmp_path / "out" / "fan.png"
    result = robustness_study(path, line_law(), runs=100, plot=plot)
    assert result.runs == 100 and result.loop("closed loop").success_share == 1.0
    assert plot.read_bytes().startswith(b"\x89PNG")
    own = robustness_study(path, None, runs=50, seed=2)  # the scenario's actions, open loop only
    assert [loop.name for loop in own.loops] == ["open loop"] and own.seed == 2
    s = scenarios.read(path)
    reference = scenario_law(s, model())
    assert reference.steps == 100 and np.allclose(reference.x_ref[-1], [2.0, 0.0, 0.0], atol=1e-9)
    with pytest.raises(InputError, match="runs=0: give a whole number in"):
        robustness_study(path, None, runs=0)
    with pytest.raises(InputError, match=r"--plot .*fan.csv: a plot is written as .png or .svg"):
        robustness_study(path, None, runs=5, plot=tmp_path / "fan.csv")
    # a study of hours is refused before any work (10^6 runs × 10^5 steps × 2 loops)
    with pytest.raises(InputError, match=r"200,000,000,000 run-steps, more than one study takes"):
        law = line_law(steps=1)
        long = 100_000
        robustness_study(
            path,
            replace(law, x_ref=np.zeros((long + 1, 3)), u_ref=np.zeros((long, 2)), gains=np.ones((long, 2, 3))),
            runs=1_000_000,
        )
    svg = tmp_path / "fan.svg"
    robustness_study(s, reference, model=model(), runs=20, plot=svg)
    assert b"<svg" in svg.read_bytes()[:400]


def test_a_law_of_another_model_is_refused(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(f'[model]\nfile = "{MODEL_FILE.as_posix()}"\n{START}', encoding="utf-8")
    law = replace(line_law(), model_name="Unicycle")
    with pytest.raises(InputError, match="the tracking law is for `Unicycle`"):
        robustness_study(path, law)


@pytest.mark.skipif(not HAS_CC, reason="no working C compiler")
def test_the_native_judge_of_many_runs_agrees_with_the_planning_rules_in_python(tmp_path):
    """`dcml_plan_judge_rows` (one step of every run in C) against `PlanningProblem.valid` and the
    clearance rule in Python, on moves among a circle, a box, a polygon and the workspace's sides."""
    from dcml.control.montecarlo import Judge

    s = scenario(
        tmp_path,
        LINE_PLAN.replace("robot_radius = 0.04", "robot_radius = 0.05\nworkspace = [-1, -1, 3, 1]")
        + "[[plan.obstacles]]\ncircle = [1.0, 0.2, 0.1]\n[[plan.obstacles]]\nbox = [0.3, -0.5, 0.6, -0.2]\n"
        "[[plan.obstacles]]\npolygon = [[1.5, 0.3], [1.9, 0.3], [1.7, 0.7]]\n",
    )
    m = model()
    problem = bind_plan(s, m)
    rng = np.random.default_rng(5)
    A = np.column_stack([rng.uniform(-1.1, 3.1, 20000), rng.uniform(-1.1, 1.1, 20000), rng.uniform(-3, 3, 20000)])
    B = A + rng.normal(scale=0.03, size=A.shape)
    codes = {}
    for engine in ("native", "numpy"):
        found = np.zeros(len(A), dtype=np.int32)
        Judge(m, problem, engine).codes(A, B, found)
        codes[engine] = found
    np.testing.assert_array_equal(codes["native"], codes["numpy"])
    assert {int(c) for c in codes["native"]} == {0, 1, 2, 5}  # allowed, outside, collision, not cleared
