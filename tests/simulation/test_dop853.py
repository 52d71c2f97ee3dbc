"""DOP853 in the native engine (issue 24): Hairer's 8(5,3) pair with SciPy's step control (its 5th/3rd-order
error combination, factors and first step) and its 7th-order dense output, through the same output loop,
restarts, limits and checks as RK45. Before, `methods.NATIVE` had no DOP853: `engine="native"` refused it and
`engine="auto"` ran SciPy."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from dcml.cli.main import main
from dcml.simulation import LimitError, SimulationError, methods, native, simulate

from .models import BART, BART_X0, DIFF_DRIVE, EXAMPLES, LIMITED_CAR, model
from .test_dense_output import BART_U, OSCILLATOR, _drive_circle
from .test_engines import BLOWUP, SQRT

pytestmark = pytest.mark.skipif(native.unavailable() is not None, reason="no working C compiler")

MODES = pytest.mark.parametrize("dense", [True, False], ids=["dense", "landing"])
DRIVE_U = {"u_l": 2.0, "u_r": 3.0}


def dop853(m, x0, actions, t_end, **options):
    return simulate(m, x0, actions, t_end, method="DOP853", engine=options.pop("engine", "native"), **options)


def test_dop853_is_a_native_method_and_auto_runs_it_natively():
    assert "DOP853" in methods.NATIVE
    for engine in ("native", "auto"):
        tr = dop853(model(DIFF_DRIVE), [0, 0, 0], DRIVE_U, 1.0, engine=engine)
        assert (tr.engine, tr.method) == ("native", "DOP853")


@MODES
def test_a_linear_ode_matches_its_closed_form_at_every_output(dense):
    """The oscillator p = u + (p0 - u) cos(2t) at the default tolerances (rtol 1e-8, atol 1e-10): a step
    landing on each output is within the tolerance, the 7th-order interpolant between the long steps of an
    8th-order method within 10x it (4.3e-8 here, as SciPy's DOP853)."""
    tr = dop853(model(OSCILLATOR), {"p": 1.0, "q": 0.0}, {"u": 0.5}, 20.0, outputs=0.1, dense=dense)
    assert len(tr) == 201 and tr.t[-1] == 20.0
    atol = 1e-7 if dense else 1e-10
    np.testing.assert_allclose(tr["p"], 0.5 + 0.5 * np.cos(2 * tr.t), rtol=0, atol=atol)
    np.testing.assert_allclose(tr["q"], -np.sin(2 * tr.t), rtol=0, atol=atol)


@MODES
def test_the_unicycle_with_constant_actions_matches_its_circle(dense):
    tr = dop853(model(DIFF_DRIVE), [0, 0, 0], DRIVE_U, 10.0, outputs=0.1, dense=dense)
    x, y, _ = _drive_circle(tr.t, 2.0, 3.0)
    assert len(tr) == 101
    if dense:  # 101 outputs from a handful of long steps: nearly all between two steps
        assert tr.steps < 20
    else:  # a step ends on every output
        assert tr.steps >= 100
    np.testing.assert_allclose(tr["x"], x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(tr["y"], y, rtol=0, atol=1e-9)


def _solve_ivp_dop853(m, start, actions, t_eval):
    """SciPy's DOP853 with `t_eval` over the differential configurations of m (the generated rhs) from
    `start` (every configuration), at the default tolerances."""
    import dcml.numeric
    from scipy.integrate import solve_ivp

    fun, _ = dcml.numeric.compile(m).ode([actions[a.name] for a in m.actions])
    diff = [i for i, c in enumerate(m.configs) if not m.is_algebraic(c.name)]

    def rhs(t, z):
        y = start.copy()
        y[diff] = z
        return np.asarray(fun(t, y))[diff]

    sol = solve_ivp(rhs, (0.0, t_eval[-1]), start[diff], method="DOP853", rtol=1e-8, atol=1e-10, t_eval=t_eval)
    return sol, diff


@pytest.mark.parametrize("case", ["BART", "drive"])
def test_the_native_dop853_takes_scipys_steps_and_gives_its_outputs(case):
    """The same steps and evaluations as the SciPy engine's DOP853 and the same outputs to rounding; against
    `solve_ivp(DOP853, t_eval=…)` directly, the same final state to the tolerance and about its evaluations
    (it also computes the interpolant of a step whose only output is the step's end)."""
    m, x0, u = (model(BART), BART_X0, BART_U) if case == "BART" else (model(DIFF_DRIVE), [0, 0, 0], DRIVE_U)
    native_run = dop853(m, x0, u, 10.0, outputs=0.1)
    scipy_run = dop853(m, x0, u, 10.0, outputs=0.1, engine="scipy")
    assert (native_run.steps, native_run.nfev) == (scipy_run.steps, scipy_run.nfev)
    np.testing.assert_allclose(native_run.y, scipy_run.y, rtol=0, atol=1e-12)
    reference, diff = _solve_ivp_dop853(m, native_run.y[0], u, np.linspace(0.0, 10.0, 101))
    assert reference.nfev - 3 * native_run.steps <= native_run.nfev <= 1.1 * reference.nfev
    gap = np.remainder(native_run.y[-1, diff] - reference.y[:, -1] + math.pi, 2 * math.pi) - math.pi  # angles wrap
    assert np.abs(gap).max() < 1e-9
    rk45 = simulate(m, x0, u, 10.0, outputs=0.1, engine="native")
    assert native_run.steps < rk45.steps  # an 8th-order method: far longer steps


def test_dense_outputs_between_steps_cost_three_evaluations_per_step_and_change_no_step():
    """DOP853's interpolant needs three more stages in a step that holds an output: the steps are those of
    the run that reports every step (their ends the same bits), each output between them within the
    tolerance of the run that lands a step on it, in far fewer evaluations than landing."""
    m = model(BART)
    every_step = dop853(m, BART_X0, BART_U, 10.0)
    dense = dop853(m, BART_X0, BART_U, 10.0, outputs=0.1)
    landing = dop853(m, BART_X0, BART_U, 10.0, outputs=0.1, dense=False)
    assert dense.steps == every_step.steps and dense.y[-1].tolist() == every_step.y[-1].tolist()
    assert every_step.nfev < dense.nfev <= every_step.nfev + 3 * every_step.steps
    assert 2 * dense.nfev < landing.nfev
    between = ~np.isin(dense.t, every_step.t)
    assert between.sum() > 90
    np.testing.assert_allclose(dense.y[between], landing.y[between], rtol=0, atol=1e-8)


def test_a_schedule_switch_ends_a_step_and_restarts_the_solver():
    m = model(DIFF_DRIVE)
    schedule = [(1.3, DRIVE_U), (math.inf, {"u_l": 4.0, "u_r": 1.0})]
    every_step = dop853(m, [0, 0, 0], schedule, 6.0)
    assert 1.3 in every_step.t.tolist()
    tr = dop853(m, [0, 0, 0], schedule, 6.0, outputs=0.1)
    assert tr.steps == every_step.steps and tr.y[-1].tolist() == every_step.y[-1].tolist()
    x1, y1, theta1 = (float(v[0]) for v in _drive_circle(np.array([1.3]), 2.0, 3.0))
    before, after = tr.t < 1.3, tr.t >= 1.3
    x, y, _ = _drive_circle(tr.t[before], 2.0, 3.0)
    np.testing.assert_allclose(tr["x"][before], x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(tr["y"][before], y, rtol=0, atol=1e-8)
    x, y, _ = _drive_circle(tr.t[after] - 1.3, 4.0, 1.0, theta1, x1, y1)
    np.testing.assert_allclose(tr["x"][after], x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(tr["y"][after], y, rtol=0, atol=1e-8)


@MODES
def test_a_limit_stops_the_run_at_the_crossing_with_every_output_before_it(dense):
    start = {"x": 0, "y": 0, "theta": 0, "phi": 0}
    actions = {"v": 0.5, "w": "0.3 * cos(t) + 0.2"}
    with pytest.raises(LimitError) as caught:
        simulate(model(LIMITED_CAR), start, actions, 10.0, outputs=0.05, engine="scipy")
    crossing = caught.value.crossing.time
    with pytest.raises(LimitError) as caught:
        dop853(model(LIMITED_CAR), start, actions, 10.0, outputs=0.05, dense=dense)
    trajectory = caught.value.trajectory
    assert caught.value.crossing.limit.name == "phi"
    assert caught.value.crossing.time == pytest.approx(crossing, abs=1e-7)
    assert trajectory.t[-1] == caught.value.crossing.time
    expected = [t for t in np.arange(0, 10.0 + 1e-9, 0.05) if t < trajectory.t[-1]]
    np.testing.assert_allclose(trajectory.t[:-1], expected, rtol=0, atol=1e-12)
    assert trajectory["phi"][-1] == pytest.approx(0.6, abs=1e-7)


@pytest.mark.parametrize("outputs", [None, 0.05])
def test_nan_in_f_stops_the_run_naming_the_equation(outputs):
    """With outputs between steps too (the interpolant's extra stages evaluate f there)."""
    with pytest.raises(SimulationError) as error:
        dop853(model(SQRT), {"s": 0.0}, {"v": 1.0}, 5.0, outputs=outputs)
    e = error.value
    assert e.equation == "w", e.message
    assert 0.5 < e.time < 1.5 and e.state["s"] > 1.0
    assert "native: the equation `w` gives nan" in e.message


def test_a_solution_that_blows_up_stops_the_run():
    with pytest.raises(SimulationError) as error:
        dop853(model(BLOWUP), {"s": 1.0}, {"v": 1.0}, 2.0)
    assert error.value.equation == "d(s)" and 0.9 < error.value.time <= 1.0 + 1e-6, error.value.message


def test_a_scenario_s_method_dop853_runs_natively(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    drive = EXAMPLES / "differential-drive.dcml"
    scenario.write_text(f'[model]\nfile = "{drive}"\n[simulation]\nt_end = 2\ndt = 0.05\nmethod = "DOP853"\n')
    args = ["simulate", "--scenario", str(scenario), "--x0", "x=0", "y=0", "theta=0", "-u", "u_l=4", "u_r=6"]
    assert main([*args, "--format", "json", "-o", str(tmp_path / "out.csv")]) == 0, capsys.readouterr().err
    summary = json.loads(capsys.readouterr().out)
    assert (summary["engine"], summary["method"], summary["outputs"]) == ("native", "DOP853", 41)
