"""The warm native path with few Python frames (`dcml.simulation.warm`, issue 24): what it answers is
the general path's answer to the bit, what it returns no later call changes, and every start it must
not answer (a bad one, one outside its limits, a singular one, a run that crosses a limit or is
interrupted) gets the general path's error, warning or interrupt."""

from __future__ import annotations

import math
import os
import signal
import sys
import threading
import warnings

import numpy as np
import pytest
from dcml.simulation import LimitError, LimitWarning, SimulationError, native, prepare, simulate
from dcml.simulation.engine import _simulate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .models import BART, BART_X0, DIFF_DRIVE, LIMITED_CAR, SIGNED, model

pytestmark = pytest.mark.skipif(native.unavailable() is not None, reason="no C compiler: no native engine")

OUTPUTS = [0.1 * k for k in range(31)]
DRIVE_U = {"u_l": 2.0, "u_r": 3.5}
BART_U = {"left_f_s": 2.0, "right_f_s": 9.0, "left_r_s": 9.0, "right_r_s": 1.0}


def bits(trajectory) -> tuple:
    """Everything a trajectory says, its arrays by their bits (a zero's sign, NaN's payload too)."""
    fields = dict(vars(trajectory))
    arrays = tuple((fields.pop(name).tobytes(), getattr(trajectory, name).shape) for name in ("t", "y", "u"))
    fields.pop("wall_time")  # a clock
    return arrays, sorted(fields.items(), key=lambda item: item[0]), type(trajectory.steps), type(trajectory.nfev)


def general(setup, x0):
    """The general path's answer (`engine._simulate`, which never takes the warm path): bits or the error."""
    try:
        return bits(_simulate(setup, x0))
    except SimulationError as error:
        return type(error), str(error)


def outcome(run, x0):
    try:
        return bits(run(x0))
    except SimulationError as error:
        return type(error), str(error)


finite = st.floats(min_value=-50.0, max_value=50.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    x=finite,
    y=finite,
    theta=st.floats(min_value=-20.0, max_value=20.0),
    length=st.floats(min_value=0.05, max_value=1.0),
    radius=st.floats(min_value=0.01, max_value=0.3),
    as_list=st.booleans(),
)
def test_the_drives_warm_path_gives_the_general_paths_bits(x, y, theta, length, radius, as_list):
    m = model(DIFF_DRIVE)
    run = prepare(m, DRIVE_U, 3.0, outputs=OUTPUTS, engine="native")
    params = {"L": length, "r": radius}
    setup = run.with_params(params)
    x0 = [x, y, theta] if as_list else {"theta": theta, "x": x, "y": y}  # any order of names
    fast = setup.warm(x0)
    assert fast is not None  # the warm path answered (else this test compares the general path with itself)
    expected = general(setup, x0)
    assert bits(fast) == expected
    assert outcome(lambda x0: run.simulate(x0, params=params), x0) == expected
    kw = {"params": params, "outputs": OUTPUTS, "engine": "native"}
    for _ in range(2):  # the second call recalls the first's setup (`engine._LAST`)
        assert outcome(lambda x0: simulate(m, x0, DRIVE_U, 3.0, **kw), x0) == expected


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    front=st.tuples(finite, finite, st.floats(-7.0, 7.0)),
    rear=st.tuples(finite, finite, st.floats(-7.0, 7.0)),
    half_axis=st.floats(min_value=0.05, max_value=1.0),
    offset=st.floats(min_value=0.0, max_value=0.5),
    with_start=st.booleans(),
)
def test_barts_warm_path_gives_the_general_paths_bits(front, rear, half_axis, offset, with_start):
    """BART's algebraic configurations are computed in C from the differential ones; a start with both
    units at one point is singular: the same error either way."""
    m = model(BART)
    outputs = OUTPUTS if with_start else OUTPUTS[1:]  # without t = 0 the first row is dropped
    run = prepare(m, BART_U, 3.0, outputs=outputs, engine="native")
    params = {"tt_wheel_half_axis": half_axis, "tt_steer_offset": offset}
    setup = run.with_params(params)
    names = ("x_front", "y_front", "phi_front", "x_rear", "y_rear", "phi_rear")
    x0 = dict(zip(names, (*front, *rear), strict=True))
    expected = general(setup, x0)
    fast = setup.warm(x0)
    if isinstance(expected[0], tuple):
        assert fast is not None and bits(fast) == expected
    else:  # singular: the warm path leaves it to the general path
        assert fast is None
    assert outcome(lambda x0: run.simulate(x0, params=params), x0) == expected
    kw = {"params": params, "outputs": outputs, "engine": "native"}
    for _ in range(2):  # the second call recalls the first's setup (`engine._LAST`)
        assert outcome(lambda x0: simulate(m, x0, BART_U, 3.0, **kw), x0) == expected


def test_a_returned_trajectory_is_not_changed_by_a_later_call():
    m = model(BART)
    run = prepare(m, BART_U, 3.0, outputs=OUTPUTS, engine="native")
    first = run(BART_X0)
    kept = bits(first)
    for k in range(5):  # other starts, the same prepared call and its buffers
        run({**BART_X0, "x_front": 1.0 + k, "x_rear": -1.0 - k})
        simulate(m, {**BART_X0, "y_front": 0.1 * k}, BART_U, 3.0, outputs=OUTPUTS, engine="native")
    assert bits(first) == kept
    first.y[0, 0] = 123.0  # and the caller may write into it without changing the next answer
    assert bits(run(BART_X0)) == kept


BAD_STARTS = [
    [0.0, 0.0],  # too few
    [0.0, 0.0, 0.0, 0.0],  # too many
    [0.0, math.nan, 0.0],
    [0.0, math.inf, 0.0],
    (0.0, -math.inf, 0.0),
    [0.0, True, 0.0],
    [0.0, "1", 0.0],
    [0.0, None, 0.0],
    {"x": 0.0, "y": 0.0},  # one missing
    {"x": 0.0, "y": 0.0, "theta": 0.0, "z": 1.0},  # one unknown
    {"x": 0.0, "y": 0.0, "theta": 0.0, "u_l": 1.0},  # an action
    {"x": 0.0, "y": 0.0, "theta": 0.0, "L": 1.0},  # a parameter
    {"x": 0.0, "y": math.nan, "theta": 0.0},
    {"x": 0.0, "y": 1e400, "theta": 0.0},
    {"x": False, "y": 0.0, "theta": 0.0},
    {"x": 0.0, "y": 0.0, "theta": 10**400},
    "x=0",
    b"\x00\x00\x00",
    0.0,
    None,
]


@pytest.mark.parametrize("x0", BAD_STARTS, ids=repr)
def test_a_bad_start_gets_the_general_paths_error(x0):
    m = model(DIFF_DRIVE)
    run = prepare(m, DRIVE_U, 3.0, outputs=OUTPUTS, engine="native")
    expected = general(run, x0)
    assert expected[0] is SimulationError
    assert outcome(run.simulate, x0) == expected
    assert outcome(lambda x0: simulate(m, x0, DRIVE_U, 3.0, outputs=OUTPUTS, engine="native"), x0) == expected


def test_starts_the_warm_path_leaves_to_the_general_path_give_its_answer():
    """Ints, a NumPy array, algebraic values that agree or disagree: answered as before."""
    m = model(BART)
    run = prepare(m, BART_U, 3.0, outputs=OUTPUTS, engine="native")
    given = simulate(m, {**BART_X0, "x": 0.0, "y": 0.0}, BART_U, 3.0, outputs=OUTPUTS, engine="native")
    for x0 in ({**BART_X0, "x": 0.0, "y": 0.0}, {**BART_X0, "x": 0.3}, {**BART_X0, "x_front": 1}, np.zeros(6) + 0.5):
        assert outcome(run.simulate, x0) == general(run, x0)
    assert bits(run({**BART_X0, "x": 0.0, "y": 0.0})) == bits(given)
    with pytest.raises(SimulationError, match="x0: "):
        run({**BART_X0, "x": 0.3})


def test_a_start_outside_its_limits_and_a_singular_one_get_the_general_paths_error():
    car = model(LIMITED_CAR)
    run = prepare(car, {"v": 0.5, "w": 0.0}, 1.0, outputs=[0.5, 1.0], engine="native")
    for x0 in ([0.0, 0.0, 0.0, 0.7], [0.0, 0.0, 0.0, -1.0]):
        expected = general(run, x0)
        assert expected[0] is SimulationError and "phi" in expected[1]
        assert outcome(run.simulate, x0) == expected
    bart = model(BART)
    together = {**BART_X0, "x_front": 0.0, "x_rear": 0.0}  # both units at one point: theta cannot be computed
    run = prepare(bart, BART_U, 1.0, outputs=[0.5, 1.0], engine="native")
    expected = general(run, together)
    assert expected[0] is SimulationError and "singular" in expected[1]
    assert outcome(run.simulate, together) == expected


def test_a_run_that_leaves_its_limits_warns_or_stops_as_the_general_path():
    car = model(LIMITED_CAR)
    actions = {"v": "2*sin(t)", "w": 0.0}  # v leaves [-0.8, 0.8] during the run
    warned = prepare(car, actions, 1.0, on_limit="warn", engine="native")
    with pytest.warns(LimitWarning) as heard:
        tr = warned.simulate([0.0, 0.0, 0.0, 0.0])
    assert {w.filename for w in heard} == {__file__}  # heard where it was called, as before
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LimitWarning)
        assert bits(tr) == general(warned, [0.0, 0.0, 0.0, 0.0])
    assert [c.limit.name for c in tr.crossings] == ["v"]
    stopped = prepare(car, actions, 1.0, engine="native")
    with pytest.raises(LimitError) as caught:
        stopped.simulate([0.0, 0.0, 0.0, 0.0])
    assert caught.value.trajectory.t[-1] < 1.0 and caught.value.crossing.limit.name == "v"


def test_ctrl_c_during_a_warm_call_stops_it():
    """The warm path keeps the interrupt watch: Ctrl-C in the middle of a long C call ends it with
    KeyboardInterrupt (before the run's end, minutes away), not after it, nor lost."""
    m = model(DIFF_DRIVE)
    hook = sys.unraisablehook
    assert prepare(m, DRIVE_U, 1.0, engine="native").warm([0.0, 0.0, 0.0]) is not None
    assert sys.unraisablehook is hook  # put back after a call
    run = prepare(m, DRIVE_U, 1e7, outputs=100.0, engine="native")
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    try:
        with pytest.raises(KeyboardInterrupt):
            timer.start()  # (inside: however late the signal comes, it is the block's)
            run.warm([0.0, 0.0, 0.0])
    finally:
        timer.cancel()
    assert sys.unraisablehook is hook  # and after an interrupted one


# -- the last call's setup, recalled without its key (`engine._LAST`) ---------------------------------


@pytest.mark.parametrize("engine", ["native", "scipy"])
def test_inputs_changed_in_place_between_two_calls_are_seen(engine):
    """The same dict or list, changed between two calls in a row (the case the recall is for): each
    change seen, a zero's sign and a value's type too."""
    m = model(SIGNED)
    params = {"s": 0.0}
    actions = {"v": 1.0}
    up = simulate(m, [0.0, 0.0], actions, 1.0, params=params, engine=engine)
    params["s"] = -0.0  # equal to 0.0, another result (theta0 = -pi)
    down = simulate(m, [0.0, 0.0], actions, 1.0, params=params, engine=engine)
    assert up.final["y"] > 0.9 and down.final["y"] < -0.9
    actions["v"] = True  # equal to 1.0, refused
    with pytest.raises(SimulationError, match="True"):
        simulate(m, [0.0, 0.0], actions, 1.0, params=params, engine=engine)
    actions["v"] = 2.0
    assert simulate(m, [0.0, 0.0], actions, 1.0, params=params, engine=engine).final["y"] < -1.8
    times = [0.25, 0.5, 1.0]
    simulate(m, [0.0, 0.0], actions, 1.0, params=params, outputs=times, engine=engine)
    times[1] = 0.75
    assert simulate(m, [0.0, 0.0], actions, 1.0, params=params, outputs=times, engine=engine).t.tolist() == times
    with pytest.raises(SimulationError, match="t_end"):
        simulate(m, [0.0, 0.0], actions, True, params=params, outputs=times, engine=engine)  # == 1, refused
    assert simulate(m, [0.0, 0.0], actions, 1, params=params, outputs=times, engine=engine).t.tolist() == times


@pytest.mark.parametrize("engine", ["native", "scipy"])
def test_a_schedule_changed_in_place_between_two_calls_is_seen(engine):
    m = model(DIFF_DRIVE)
    schedule = [(0.5, {"u_l": 1.0, "u_r": 2.0}), (math.inf, {"u_l": 2.0, "u_r": 1.0})]

    def run():
        return simulate(m, [0.0, 0.0, 0.0], schedule, 1.0, outputs=[0.25, 0.75, 1.0], engine=engine)

    first = run()
    assert bits(run()) == bits(first)  # recalled
    schedule[1][1]["u_r"] = 3.0  # a row's value
    assert run().u[-1].tolist() == [2.0, 3.0]
    schedule[0] = (0.8, schedule[0][1])  # a segment's end
    assert run().u[1].tolist() == [1.0, 2.0]
    schedule[0] = (0.8, {"u_l": 1.0, "u_r": True})  # a row's value equal to 1.0, refused
    with pytest.raises(SimulationError, match="True"):
        run()
    schedule[0] = (1, {"u_l": 1.0, "u_r": 2.0})  # an int end: the same result as 1.0
    assert run().u[-1].tolist() == [2.0, 3.0]
    schedule[0] = (True, schedule[0][1])  # an end equal to 1, refused
    with pytest.raises(SimulationError, match="until_t must be a number, not True"):
        run()
    schedule[0] = (1.0, schedule[0][1])
    schedule.insert(0, (0.3, {"u_l": 5.0, "u_r": 5.0}))  # one segment more
    assert run().u[0].tolist() == [5.0, 5.0]


@pytest.mark.parametrize("engine", ["native", "scipy"])
def test_a_prepared_calls_parameters_changed_in_place_are_seen(engine):
    m = model(SIGNED)
    run = prepare(m, {"v": 1.0}, 1.0, engine=engine)
    params = {"s": 0.0}
    up = run.simulate([0.0, 0.0], params=params)
    params["s"] = -0.0
    down = run.simulate([0.0, 0.0], params=params)
    assert up.final["y"] > 0.9 and down.final["y"] < -0.9
    params["s"] = False  # == 0.0, refused
    with pytest.raises(SimulationError, match="`s`"):
        run.simulate([0.0, 0.0], params=params)
    assert bits(run.simulate([0.0, 0.0], params={"s": 0.0})) == bits(up)


def test_a_recalled_setup_is_made_again_when_its_library_is_no_longer_loaded(monkeypatch):
    from dcml.simulation import native_build

    m = model(DIFF_DRIVE)
    first = simulate(m, [0.0, 0.0, 0.0], DRIVE_U, 1.0, engine="native")
    monkeypatch.setattr(native_build, "_LOADED", {})  # as if the library were unloaded: nothing is found
    again = simulate(m, [0.0, 0.0, 0.0], DRIVE_U, 1.0, engine="native")
    assert bits(again) == bits(first)
    assert native_build.find(again_lib_key(m)) is not None  # loaded again, not the stale call reused


def again_lib_key(m) -> str:
    from dcml.simulation.engine import _LAST

    return _LAST[0][-1].call.lib.key
