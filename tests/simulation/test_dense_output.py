"""Output times from the solver's interpolant (`dense=True`, the default for the adaptive methods) or by
landing a step on each (`dense=False`), on both engines: as accurate as the closed forms allow at the same
tolerances, far fewer evaluations of f than landing (as SciPy's RK45 with `t_eval`), a schedule's switch
still ends a step and restarts the solver, and limits still stop the run at the crossing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dcml.simulation import LimitError, SimulationError, simulate

from .models import BART, BART_X0, DIFF_DRIVE, LIMITED_CAR, model

ENGINES = ["native", "scipy"]
MODES = [True, False]

# A linear ODE (an undamped oscillator about u): p = u + (p0 - u) cos(w t), q = -(p0 - u) w sin(w t).
OSCILLATOR = """
BEGIN Oscillator
ACTION : u;
PARAM : w = 2.0;
CONFIG : p, q;
d(p) = q;
d(q) = w * w * (u - p);
END;
"""

BART_U = {"left_f_s": 2.0, "right_f_s": 9.0, "left_r_s": 9.0, "right_r_s": 1.0}


def _drive_circle(t, ul: float, ur: float, theta0: float = 0.0, x0: float = 0.0, y0: float = 0.0):
    """The differential drive's closed form under constant wheel speeds from (x0, y0, theta0)."""
    r, L = 0.033, 0.16
    v, w = r / 2 * (ul + ur), r / L * (ur - ul)
    R = v / w
    theta = theta0 + w * t
    return x0 + R * (np.sin(theta) - math.sin(theta0)), y0 - R * (np.cos(theta) - math.cos(theta0)), theta


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("dense", MODES, ids=["dense", "landing"])
def test_a_linear_ode_matches_its_closed_form_at_every_output(engine, dense):
    tr = simulate(model(OSCILLATOR), {"p": 1.0, "q": 0.0}, {"u": 0.5}, 20.0, outputs=0.1, engine=engine, dense=dense)
    assert len(tr) == 201 and tr.t[-1] == 20.0
    np.testing.assert_allclose(tr["p"], 0.5 + 0.5 * np.cos(2 * tr.t), rtol=0, atol=1e-7)
    np.testing.assert_allclose(tr["q"], -np.sin(2 * tr.t), rtol=0, atol=2e-7)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("dense", MODES, ids=["dense", "landing"])
def test_the_unicycle_with_constant_actions_matches_its_circle(engine, dense):
    tr = simulate(model(DIFF_DRIVE), [0, 0, 0], {"u_l": 2.0, "u_r": 3.0}, 10.0, outputs=0.1, engine=engine, dense=dense)
    x, y, _ = _drive_circle(tr.t, 2.0, 3.0)
    assert len(tr) == 101
    np.testing.assert_allclose(tr["x"], x, rtol=0, atol=1e-7)
    np.testing.assert_allclose(tr["y"], y, rtol=0, atol=1e-7)


def test_both_engines_interpolate_the_same_steps():
    """The native RK45 has SciPy's step control and SciPy's interpolant: the same evaluations and,
    to rounding, the same outputs."""
    runs = {e: simulate(model(BART), BART_X0, BART_U, 10.0, outputs=0.1, engine=e) for e in ENGINES}
    native, scipy_ = runs["native"], runs["scipy"]
    assert (native.steps, native.nfev) == (scipy_.steps, scipy_.nfev)
    np.testing.assert_allclose(native.y, scipy_.y, rtol=0, atol=1e-12)


@pytest.mark.parametrize("engine", ENGINES)
def test_outputs_cost_no_evaluations_of_f_beyond_scipys_rk45(engine):
    """BART 10 s at rtol 1e-8, atol 1e-10 with 101 outputs: the steps the tolerances need, as
    `solve_ivp(RK45, t_eval=…)` over the same differential configurations (landing on each output
    took 1.4x those; the differential drive's 719 against 86)."""
    from scipy.integrate import solve_ivp

    m = model(BART)
    tr = simulate(m, BART_X0, BART_U, 10.0, outputs=0.1, engine=engine)
    landing = simulate(m, BART_X0, BART_U, 10.0, outputs=0.1, engine=engine, dense=False)
    every_step = simulate(m, BART_X0, BART_U, 10.0, engine=engine)
    reference = _solve_ivp_differential(m, tr.y[0], BART_U, 10.0, np.linspace(0, 10, 101), solve_ivp)
    assert tr.nfev <= 1.2 * reference.nfev
    assert tr.nfev == every_step.nfev  # the outputs cost nothing
    assert landing.nfev > 1.2 * reference.nfev
    drive = model(DIFF_DRIVE)
    dense_drive = simulate(drive, [0, 0, 0], {"u_l": 2.0, "u_r": 3.0}, 10.0, outputs=0.1, engine=engine)
    landing_drive = simulate(drive, [0, 0, 0], {"u_l": 2.0, "u_r": 3.0}, 10.0, outputs=0.1, engine=engine, dense=False)
    assert dense_drive.nfev * 4 < landing_drive.nfev


def _solve_ivp_differential(m, start, actions, t_end, t_eval, solve_ivp):
    """SciPy's RK45 with `t_eval` over the differential configurations of m (the generated rhs) from
    `start` (every configuration)."""
    import dcml.numeric

    numeric = dcml.numeric.compile(m)
    fun, _ = numeric.ode([actions[a.name] for a in m.actions])
    diff = [i for i, c in enumerate(m.configs) if not m.is_algebraic(c.name)]

    def rhs(t, z):
        y = start.copy()
        y[diff] = z
        return np.asarray(fun(t, y))[diff]

    return solve_ivp(rhs, (0.0, t_end), start[diff], method="RK45", rtol=1e-8, atol=1e-10, t_eval=t_eval)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_schedule_switch_still_ends_a_step_and_restarts_the_solver(engine):
    """The dense run takes the steps of the run that reports every step (whose times hold the
    switch exactly), so its evaluations and its last state are theirs; its outputs follow the
    closed form of each arc."""
    m = model(DIFF_DRIVE)
    schedule = [(1.3, {"u_l": 2.0, "u_r": 3.0}), (math.inf, {"u_l": 4.0, "u_r": 1.0})]
    every_step = simulate(m, [0, 0, 0], schedule, 6.0, engine=engine)
    assert 1.3 in every_step.t.tolist()
    tr = simulate(m, [0, 0, 0], schedule, 6.0, outputs=0.1, engine=engine)
    assert tr.nfev == every_step.nfev and tr.steps == every_step.steps
    assert tr.y[-1].tolist() == every_step.y[-1].tolist()
    x1, y1, theta1 = (float(v[0]) for v in _drive_circle(np.array([1.3]), 2.0, 3.0))
    before, after = tr.t < 1.3, tr.t >= 1.3
    x, y, _ = _drive_circle(tr.t[before], 2.0, 3.0)
    np.testing.assert_allclose(tr["x"][before], x, rtol=0, atol=1e-7)
    np.testing.assert_allclose(tr["y"][before], y, rtol=0, atol=1e-7)
    x, y, _ = _drive_circle(tr.t[after] - 1.3, 4.0, 1.0, theta1, x1, y1)
    np.testing.assert_allclose(tr["x"][after], x, rtol=0, atol=1e-7)
    np.testing.assert_allclose(tr["y"][after], y, rtol=0, atol=1e-7)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_limit_stops_a_dense_run_at_the_crossing_with_every_output_before_it(engine):
    """Sparse solver steps span several outputs: those before the crossing are kept, none after."""
    start = {"x": 0, "y": 0, "theta": 0, "phi": 0}
    actions = {"v": 0.5, "w": "0.3 * cos(t) + 0.2"}
    runs = {}
    for dense in MODES:
        with pytest.raises(LimitError) as caught:
            simulate(model(LIMITED_CAR), start, actions, 10.0, outputs=0.05, engine=engine, dense=dense)
        runs[dense] = caught.value
    crossing = runs[False].crossing.time
    assert runs[True].crossing.time == pytest.approx(crossing, abs=1e-7)
    trajectory = runs[True].trajectory
    assert trajectory.t[-1] == runs[True].crossing.time
    expected = [t for t in np.arange(0, 10.0 + 1e-9, 0.05) if t < trajectory.t[-1]]
    np.testing.assert_allclose(trajectory.t[:-1], expected, rtol=0, atol=1e-12)
    assert trajectory["phi"][-1] == pytest.approx(0.6, abs=1e-7)
    np.testing.assert_allclose(trajectory.y[:-1], runs[False].trajectory.y[:-1], rtol=0, atol=1e-7)


def test_dense_takes_true_or_false():
    with pytest.raises(SimulationError, match=r"^dense='yes': give True .* or False"):
        simulate(model(DIFF_DRIVE), [0, 0, 0], {"u_l": 1.0, "u_r": 1.0}, 1.0, outputs=0.1, dense="yes")


@pytest.mark.parametrize("engine", ENGINES)
def test_rk4_is_the_same_either_way(engine):
    m = model(DIFF_DRIVE)
    u = {"u_l": 2.0, "u_r": "3 + sin(t)"}
    runs = [simulate(m, [0, 0, 0], u, 2.0, method="RK4", outputs=0.05, engine=engine, dense=d) for d in MODES]
    assert runs[0].y.tolist() == runs[1].y.tolist() and runs[0].nfev == runs[1].nfev
