"""The closed loop: it converges from an offset start on a circle, the law in C gives the NumPy
fallback's states, an error across ±π is small (not 2π), the actions stay within their limits
(saturated when the start is far off), and the reference rests at its end when the loop runs past it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dcml.control import closed_loop, lqr, native_loop, reference, track

from .helpers import compiled, model

CIRCLE = {"start": {"x": 0, "y": 0, "theta": 0}, "controls": [({"u_l": 4.0, "u_r": 6.0}, 16.0)]}


def need_a_compiler():
    why = native_loop.unavailable()
    if why is not None:
        pytest.skip(why)


def test_the_loop_converges_to_the_circle_from_an_offset_start():
    drive = model("differential-drive.dcml", "DifferentialDrive")
    result = track(drive, CIRCLE, dt=0.1, offset={"x": 0.1, "y": -0.05, "theta": 0.3})
    summary = result.summary()
    plane = summary["plane_error"]
    assert plane["start"] == pytest.approx(math.hypot(0.1, 0.05))
    assert plane["final"] < 1e-4 and plane["max"] <= plane["start"] + 1e-12
    assert abs(summary["final_error"]["theta"]) < 1e-3
    assert summary["steps"] == 160 and summary["reference"] == "controls"
    # the reference itself is a trajectory of the discrete model: driven without an offset, no error
    exact = track(drive, CIRCLE, dt=0.1)
    assert np.abs(exact.errors()).max() <= 1e-12


def test_the_law_in_c_gives_the_numpy_loop(tmp_path):
    need_a_compiler()
    drive = compiled("differential-drive.dcml", "DifferentialDrive")
    ref = reference.from_controls(drive, [0, 0, 0], [([4.0, 6.0], 16.0)], 0.1, 4)
    law = lqr.tracking_law(drive, ref, lqr.weights(drive, ref))
    start = ref.x_ref[0] + [0.1, -0.05, 0.3]
    native = closed_loop.simulate_loop(drive, law, start, substeps=4, engine="native", t_end=20.0)
    numpy = closed_loop.simulate_loop(drive, law, start, substeps=4, engine="numpy", t_end=20.0)
    assert (native.engine, numpy.engine) == ("native", "numpy")
    assert native.states.shape == (201, 3) and native.actions.shape == (200, 2)
    assert np.abs(native.states - numpy.states).max() <= 1e-12
    assert np.abs(native.actions - numpy.actions).max() <= 1e-12
    # one law evaluation in C against the law's NumPy, at steps before, inside and past the reference
    rng = np.random.default_rng(1)
    for k in (-3, 0, 7, 159, 160, 400):
        x = law.reference_state(k) + rng.normal(scale=[0.3, 0.3, 3.0])
        assert np.abs(native_loop.actions(drive.model, law, k, x) - law.actions(k, x)).max() <= 1e-12


def test_an_error_across_plus_minus_pi_is_wrapped():
    """The unicycle drives a line at heading π - 0.01; the start's heading is -π + 0.01 (0.02 rad
    away across the seam, not 2π - 0.02): the error is small and the loop turns the short way."""
    unicycle = model("unicycle.dcml", "Unicycle")
    line = {"start": [0.0, 0.0, math.pi - 0.01], "controls": [([0.5, 0.0], 10.0)]}
    result = track(unicycle, line, dt=0.1, offset={"theta": -2 * math.pi + 0.02})
    e = result.errors()
    assert e[0, 2] == pytest.approx(0.02, abs=1e-12)
    assert np.abs(e[:, 2]).max() <= 0.02 + 1e-12  # never turns the long way round
    assert abs(result.summary()["final_error"]["theta"]) < 1e-3
    assert np.abs(result.loop.actions[:, 1]).max() < 1.0  # no spin at full turn rate


def test_actions_saturate_at_their_limits_and_the_loop_still_converges():
    unicycle = model("unicycle.dcml", "Unicycle")
    line = {"start": [0.0, 0.0, 0.0], "controls": [([0.5, 0.0], 20.0)]}
    result = track(unicycle, line, dt=0.1, offset={"y": 1.5}, Q={"x": 10, "y": 10, "theta": 1}, t_end=30.0)
    U = result.loop.actions
    assert U[:, 0].max() <= 1.0 and U[:, 0].min() >= -1.0 and np.abs(U[:, 1]).max() <= 2.0
    assert result.saturated().any(axis=1).mean() > 0.05  # the far start asks for more than the limits
    assert result.summary()["saturated_share"] > 0.05
    assert abs(U[0, 1]) == 2.0  # the first turn at full rate
    assert result.summary()["plane_error"]["end"] < 1e-2


def test_past_its_end_the_reference_rests_at_its_final_state():
    drive = model("differential-drive.dcml", "DifferentialDrive")
    result = track(drive, CIRCLE, dt=0.1, offset={"x": 0.05}, t_end=30.0)
    law = result.law
    assert law.steps == 300 and result.reference_steps == 160
    assert np.all(law.u_ref[160:] == 0) and np.all(law.x_ref[160:] == law.x_ref[160])
    assert np.abs(result.loop.actions[-1]).max() < 1e-3  # parked: the wheels stop
    with pytest.raises(ValueError, match="ends before the reference"):
        track(drive, CIRCLE, dt=0.1, t_end=10.0)


def test_many_runs_in_one_c_call_each_with_its_own_parameters():
    """The batch a Monte Carlo runs: starts and wheel radii differ run by run; each run's states are
    those of its own NumPy loop with its parameters."""
    need_a_compiler()
    drive = compiled("differential-drive.dcml", "DifferentialDrive")
    ref = reference.from_controls(drive, [0, 0, 0], [([4.0, 6.0], 8.0)], 0.1, 4)
    law = lqr.tracking_law(drive, ref, lqr.weights(drive, ref))
    rng = np.random.default_rng(3)
    starts = ref.x_ref[0] + rng.normal(scale=[0.05, 0.05, 0.2], size=(5, 3))
    radii = 0.033 * (1 + rng.uniform(-0.03, 0.03, size=5))
    params = np.array([[0.16, r] for r in radii])  # PARAM order: L, r
    X, U, _ = native_loop.run(drive.model, law, params, starts, law.steps, 4)
    assert X.shape == (5, 81, 3) and U.shape == (5, 80, 2)
    for i in range(5):
        own = drive.with_params({"L": 0.16, "r": float(radii[i])})
        Xi, Ui = closed_loop.numpy_loop(own, law, starts[i][None], law.steps, 4)
        assert np.abs(X[i] - Xi[0]).max() <= 1e-12 and np.abs(U[i] - Ui[0]).max() <= 1e-12
    assert np.abs(X[0] - X[1]).max() > 1e-3  # the runs differ


def test_without_a_c_compiler_the_loop_runs_with_numpy_and_says_why(monkeypatch):
    drive = compiled("differential-drive.dcml", "DifferentialDrive")
    ref = reference.from_controls(drive, [0, 0, 0], [([4.0, 6.0], 2.0)], 0.1, 1)
    law = lqr.tracking_law(drive, ref, lqr.weights(drive, ref))
    monkeypatch.setenv("CC", "no-such-compiler-dcml")
    loop = closed_loop.simulate_loop(drive, law, ref.x_ref[0], engine="auto")
    assert loop.engine == "numpy" and "no C compiler: `no-such-compiler-dcml` is not on PATH" in loop.engine_note
    with pytest.raises(closed_loop.LoopError, match="the native engine is unavailable: no C compiler"):
        closed_loop.simulate_loop(drive, law, ref.x_ref[0], engine="native")


def test_a_reference_and_a_loop_are_bounded_before_any_work():
    drive = compiled("differential-drive.dcml", "DifferentialDrive")
    with pytest.raises(reference.ReferenceError, match="more than a reference holds"):
        reference.from_controls(drive, [0, 0, 0], [([4.0, 6.0], 1e6)], 0.1, 1)
    with pytest.raises(reference.ReferenceError, match="more RK4 steps than a reference takes"):
        reference.from_controls(drive, [0, 0, 0], [([4.0, 6.0], 1e4)], 0.01, 1000)
    ref = reference.from_controls(drive, [0, 0, 0], [([4.0, 6.0], 1.0)], 0.1, 1)
    law = lqr.tracking_law(drive, ref, lqr.weights(drive, ref))
    with pytest.raises(closed_loop.LoopError, match="more than 10,000,000 RK4 steps"):
        closed_loop.simulate_loop(drive, law, ref.x_ref[0], t_end=9e4, substeps=1000)
