"""A warm `simulate` (the model's cache keeps every input's checks but the start, the engine chosen
and the native call's arrays) gives what a first call gives, and never a result kept for other
inputs: equal inputs only, the types and signs of zeros told apart, a mutated dict seen, a failed
check never kept, threads sharing one kept call."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest
from dcml.simulation import SimulationError, native, simulate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from .models import BART, CAR, DIFF_DRIVE, SIGNED, model

ENGINES = ["scipy", pytest.param("native", marks=pytest.mark.skipif(native.unavailable() is not None, reason="no cc"))]


@pytest.mark.parametrize("engine", ENGINES)
def test_a_warm_call_equals_the_first(engine):
    m = model(BART)
    x0 = {"x_front": 0.5, "y_front": 0.0, "phi_front": 0.0, "x_rear": -0.5, "y_rear": 0.0, "phi_rear": 0.0}
    u = {"left_f_s": 2.0, "right_f_s": 9.0, "left_r_s": 9.0, "right_r_s": 1.0}
    first = simulate(m, x0, u, 3.0, engine=engine)
    for _ in range(3):
        again = simulate(m, x0, u, 3.0, engine=engine)
        assert again.t.tolist() == first.t.tolist()
        assert again.y.tolist() == first.y.tolist() and again.u.tolist() == first.u.tolist()
    # only the start changes: the new start is the one integrated
    moved = simulate(m, {**x0, "x_front": 1.5, "x_rear": 0.5}, u, 3.0, engine=engine)
    assert moved.final["x_front"] - 1.0 == pytest.approx(first.final["x_front"], abs=1e-6)  # t_end: outputs differ


@pytest.mark.parametrize("engine", ENGINES)
def test_each_input_is_part_of_what_is_kept(engine):
    m = model(DIFF_DRIVE)
    base = simulate(m, [0, 0, 0], {"u_l": 1.0, "u_r": 2.0}, 1.0, engine=engine)
    params = {"L": 0.16, "r": 0.033}
    same = simulate(m, [0, 0, 0], {"u_l": 1.0, "u_r": 2.0}, 1.0, params=params, engine=engine)
    assert same.y.tolist() == base.y.tolist()
    params["r"] = 0.066  # the same dict, changed: seen
    doubled = simulate(m, [0, 0, 0], {"u_l": 1.0, "u_r": 2.0}, 1.0, params=params, engine=engine)
    assert doubled.final["theta"] == pytest.approx(2 * base.final["theta"], rel=1e-7)
    longer = simulate(m, [0, 0, 0], {"u_l": 1.0, "u_r": 2.0}, 2.0, engine=engine)
    assert longer.t[-1] == 2.0
    stepped = simulate(m, [0, 0, 0], {"u_l": 1.0, "u_r": 2.0}, 1.0, outputs=0.25, engine=engine)
    assert stepped.t.tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    faster = simulate(m, [0, 0, 0], {"u_l": 2.0, "u_r": 4.0}, 1.0, engine=engine)
    assert faster.final["theta"] == pytest.approx(2 * base.final["theta"], rel=1e-7)


@pytest.mark.parametrize("engine", ENGINES)
def test_zeros_of_either_sign_and_type_are_told_apart(engine):
    m = model(SIGNED)
    up = simulate(m, [0, 0], {"v": 1.0}, 1.0, params={"s": 0.0}, engine=engine)
    down = simulate(m, [0, 0], {"v": 1.0}, 1.0, params={"s": -0.0}, engine=engine)
    assert up.final["y"] > 0.9 and down.final["y"] < -0.9
    assert simulate(m, [0, 0], {"v": 1.0}, 1.0, params={"s": 0.0}, engine=engine).final["y"] > 0.9
    with pytest.raises(SimulationError):
        simulate(m, [0, 0], {"v": 1.0}, 1.0, params={"s": 0.0}, rtol=True, engine=engine)
    integral = simulate(m, [0, 0], {"v": 1}, 1, params={"s": 0}, engine=engine)  # ints are numbers too
    assert integral.y.tolist() == up.y.tolist()


@pytest.mark.parametrize("engine", ENGINES)
def test_a_failed_check_is_never_kept(engine):
    m = model(CAR)
    with pytest.raises(SimulationError, match="t_end"):
        simulate(m, [0, 0, 0], {"v": 1.0, "phi": 0.1}, -1.0, engine=engine)
    with pytest.raises(SimulationError, match="t_end"):
        simulate(m, [0, 0, 0], {"v": 1.0, "phi": 0.1}, -1.0, engine=engine)
    schedule = [(0.5, {"v": 1.0, "phi": 0.1})]
    for _ in range(2):
        with pytest.raises(SimulationError, match="schedule ends"):
            simulate(m, [0, 0, 0], schedule, 1.0, engine=engine)
    for _ in range(2):  # a wrong start, after a right one with the same other inputs
        simulate(m, [0, 0, 0], {"v": 1.0, "phi": 0.1}, 1.0, engine=engine)
        with pytest.raises(SimulationError, match="finite"):
            simulate(m, [0, math.nan, 0], {"v": 1.0, "phi": 0.1}, 1.0, engine=engine)


@pytest.mark.skipif(native.unavailable() is not None, reason="no cc")
def test_outputs_outgrowing_the_kept_buffer_are_all_returned():
    m = model(DIFF_DRIVE)
    args = ([0, 0, 0], {"u_l": 1.0, "u_r": 2.0}, 400.0)
    first = simulate(m, *args, engine="native", rtol=1e-12, atol=1e-14)  # every step: far more than 256 rows
    again = simulate(m, *args, engine="native", rtol=1e-12, atol=1e-14)  # now within the grown buffer
    reference = simulate(m, *args, engine="scipy", rtol=1e-12, atol=1e-14)
    assert len(first) > 1000 and first.y.tolist() == again.y.tolist() and first.t.tolist() == again.t.tolist()
    assert first.t[-1] == 400.0
    np.testing.assert_allclose(first.final["x"], reference.final["x"], atol=1e-6)


@pytest.mark.parametrize("engine", ENGINES)
def test_threads_share_a_kept_call(engine):
    m = model(CAR)
    u = {"v": 1.0, "phi": 0.3}
    starts = [[float(k), -float(k), 0.1 * k] for k in range(8)]
    expected = [simulate(m, x0, u, 2.0, engine=engine).y.tolist() for x0 in starts]
    got: dict[int, list] = {}
    errors: list[BaseException] = []

    def work(k: int) -> None:
        try:
            for _ in range(20):
                got[k] = simulate(m, starts[k], u, 2.0, engine=engine).y.tolist()
                assert got[k] == expected[k]
        except BaseException as error:
            errors.append(error)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(len(starts))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors and [got[k] for k in range(len(starts))] == expected


@pytest.mark.parametrize("engine", ENGINES)
def test_arrays_of_output_times_and_parameters_are_kept_by_their_values(engine):
    m = model(DIFF_DRIVE)
    times = np.linspace(0.0, 1.0, 11)
    first = simulate(m, [0, 0, 0], {"u_l": 1.0, "u_r": 2.0}, 1.0, outputs=times, engine=engine)
    assert first.t.tolist() == times.tolist()
    times[5] = 0.55  # the same array, changed: seen
    again = simulate(m, [0, 0, 0], {"u_l": 1.0, "u_r": 2.0}, 1.0, outputs=times, engine=engine)
    assert again.t.tolist() == times.tolist()
    wide = simulate(m, [0, 0, 0], {"u_l": 1.0, "u_r": 2.0}, 1.0, params=np.array([0.16, 0.066]), engine=engine)
    narrow = simulate(m, [0, 0, 0], {"u_l": 1.0, "u_r": 2.0}, 1.0, params=np.array([0.16, 0.033]), engine=engine)
    assert wide.final["theta"] == pytest.approx(2 * narrow.final["theta"], rel=1e-7)


def test_a_warm_call_checks_only_its_start(monkeypatch):
    from dcml.simulation import engine

    made = []
    real = engine.template
    monkeypatch.setattr(engine, "template", lambda *a, **k: made.append(1) or real(*a, **k))
    m = model(CAR)
    for k in range(3):  # equal inputs in new objects: one setup
        simulate(m, [k, 0, 0], {"v": 1.0, "phi": 0.2}, 1.5, params={"L": 2.0}, outputs=np.linspace(0, 1.5, 4))
    assert len(made) == 1
    simulate(m, [0, 0, 0], {"v": 1.0, "phi": 0.2}, 1.5, params={"L": 2.5}, outputs=np.linspace(0, 1.5, 4))
    simulate(m, [0, 0, 0], {"v": 1.0, "phi": 0.2}, 1.5, params={"L": 2.0}, outputs=np.linspace(0, 1.5, 5))
    assert len(made) == 3


@pytest.mark.parametrize(
    ("keyword", "value", "message"),
    [
        ("method", ["RK45"], "unknown method"),
        ("method", {"RK45": 1}, "unknown method"),
        ("t_end", [1.0], "t_end=\\[1.0\\] must be a finite number"),
        ("rtol", {1e-8}, "rtol=\\{1e-08\\} is out of range"),
        ("params", {"L": [0.2]}, "parameter `L` must be a number, not \\[0.2\\]"),
        ("params", [0.16, True], "parameter `r` must be a number, not True"),
        ("outputs", [[0.5]], "outputs must be"),
    ],
)
def test_an_input_of_any_type_is_an_error_not_a_traceback(keyword, value, message):
    m = model(DIFF_DRIVE)
    arguments = {"x0": [0, 0, 0], "actions": {"u_l": 1.0, "u_r": 2.0}, "t_end": 1.0, keyword: value}
    for _ in range(2):
        with pytest.raises(SimulationError, match=message):
            simulate(m, **arguments)


JUNK = [None, True, 0, -0.0, math.nan, math.inf, -1.0, "x", "", [], [1.0], {}, {"a": 1}, {1.0}, b"x", object()]


VALID = {
    "x0": [[0, 0, 0], {"x": 0.0, "y": 0.0, "theta": 0.0}, np.zeros(3)],
    "actions": [{"u_l": 1.0, "u_r": "2 + t"}, [(0.5, {"u_l": 1, "u_r": 2}), (2, {"u_l": 2, "u_r": 1})]],
    "t_end": [0.5, 1],
    "params": [None, {"L": 0.2}, [0.16, 0.033], np.array([0.16, 0.033])],
    "method": ["auto", "RK4", "LSODA", "RK45"],
    "rtol": [1e-6, 1e-9],
    "outputs": [None, 0.1, [0.25, 0.5], np.array([0.0, 0.5])],
    "engine": ["auto", "scipy", "native"],
}


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_any_inputs_give_a_trajectory_or_a_simulation_error(data):
    """Valid inputs with up to two of them replaced by anything: a trajectory or a SimulationError,
    the same the second time (through the model's cache), never another exception."""
    arguments = {name: data.draw(st.sampled_from(values), label=name) for name, values in VALID.items()}
    for name in data.draw(st.sets(st.sampled_from(list(VALID)), max_size=2), label="replaced"):
        arguments[name] = data.draw(st.sampled_from(JUNK), label=f"{name} replaced by")
    if arguments["method"] == "RK4" and not isinstance(arguments["outputs"], float):
        arguments["outputs"] = 0.1
    m = model(DIFF_DRIVE)
    outcomes = []
    for _ in range(2):
        try:
            tr = simulate(m, **arguments)
        except SimulationError as error:
            outcomes.append(str(error))
        else:
            assert np.isfinite(tr.y).all() and 0 < tr.t[-1] <= float(arguments["t_end"])
            outcomes.append(tr.y.tolist())
    assert outcomes[0] == outcomes[1]


def test_an_actions_object_is_keyed_once_and_its_setup_kept(monkeypatch):
    from dcml.simulation import Actions, engine

    made = []
    real = engine.template
    monkeypatch.setattr(engine, "template", lambda *a, **k: made.append(1) or real(*a, **k))
    m = model(CAR)
    parsed = Actions.parse(m, [(0.5, {"v": 1.0, "phi": "0.1 * t"}), (math.inf, {"v": -0.0, "phi": 0.2})])
    runs = [simulate(m, [k, 0, 0], parsed, 1.5, params={"L": 2.0}) for k in range(3)]
    assert len(made) == 1  # before: an `Actions` had no key, and every call checked and built its setup again
    assert parsed.cache_key is parsed.cache_key  # made once, with the object
    # equal content in another object shares the setup; any other value (a zero's sign too) does not
    again = Actions.parse(m, [(0.5, {"v": 1.0, "phi": "0.1 * t"}), (math.inf, {"v": -0.0, "phi": 0.2})])
    assert simulate(m, [2, 0, 0], again, 1.5, params={"L": 2.0}).y.tolist() == runs[2].y.tolist()
    assert len(made) == 1
    other = Actions.parse(m, [(0.5, {"v": 1.0, "phi": "0.1 * t"}), (math.inf, {"v": 0.0, "phi": 0.2})])
    assert other.cache_key != parsed.cache_key
    plain = simulate(m, [0, 0, 0], [(0.5, {"v": 1.0, "phi": "0.1 * t"}), (math.inf, {"v": -0.0, "phi": 0.2})], 1.5,
                     params={"L": 2.0})  # fmt: skip
    assert plain.y.tolist() == runs[0].y.tolist() and plain.u.tolist() == runs[0].u.tolist()


def test_a_schedule_of_floats_is_keyed_by_its_values_and_a_mutated_one_seen():
    m = model(DIFF_DRIVE)
    times = [0.25, 0.5, 1.0]
    schedule = [(0.5, {"u_l": 1.0, "u_r": 2.0}), (math.inf, {"u_l": 2.0, "u_r": 1.0})]
    first = simulate(m, [0, 0, 0], schedule, 1.0, outputs=times)
    times[1] = 0.75  # the same lists, changed: seen
    schedule[1][1]["u_r"] = 3.0
    again = simulate(m, [0, 0, 0], schedule, 1.0, outputs=times)
    assert again.t.tolist() == [0.25, 0.75, 1.0]
    assert again.u[-1].tolist() == [2.0, 3.0] and first.u[-1].tolist() == [2.0, 1.0]
    from dcml.simulation.cache import key_of

    assert key_of([0.5, 0.0]) != key_of([0.5, -0.0]) and key_of([1.0, 2.0]) != key_of([1.0, 2])  # bits and types


@pytest.mark.parametrize("engine", ENGINES)
def test_a_prepared_problem_gives_what_simulate_gives_to_the_bit(engine):
    from dcml.simulation import prepare

    m = model(BART)
    x0 = {"x_front": 0.5, "y_front": 0.0, "phi_front": 0.0, "x_rear": -0.5, "y_rear": 0.0, "phi_rear": 0.0}
    u = {"left_f_s": 2.0, "right_f_s": "9 + sin(t)", "left_r_s": 9.0, "right_r_s": 1.0}
    outputs = [0.1 * k for k in range(31)]
    run = prepare(m, u, 3.0, outputs=outputs, engine=engine)
    params = {"tt_wheel_half_axis": 0.25}
    for start in (x0, {**x0, "x_front": 1.5, "x_rear": 0.5}):
        for p in (None, params, None, params):
            kept = run.simulate(start, params=p)
            fresh = simulate(m, start, u, 3.0, params=p, outputs=outputs, engine=engine)
            assert kept.t.tolist() == fresh.t.tolist() and kept.engine == fresh.engine
            assert kept.y.tolist() == fresh.y.tolist() and kept.u.tolist() == fresh.u.tolist()
            assert (kept.steps, kept.nfev) == (fresh.steps, fresh.nfev)
    assert run(x0).y.tolist() == simulate(m, x0, u, 3.0, outputs=outputs, engine=engine).y.tolist()
    with pytest.raises(SimulationError, match="tt_wheel_half_axis"):
        run.simulate(x0, params={"tt_wheel_half_axis": "wide"})
    with pytest.raises(SimulationError, match="x0"):
        run.simulate({"x_front": 0.5})
    with pytest.raises(SimulationError, match="unknown engine"):
        prepare(m, u, 3.0, engine="fast")


def test_a_prepared_problem_warns_where_it_is_called():
    from dcml.simulation import LimitWarning, prepare

    from .models import LIMITED_CAR

    run = prepare(model(LIMITED_CAR), {"v": "2*sin(t)", "w": 0.0}, 1.0, on_limit="warn")
    with pytest.warns(LimitWarning) as heard:
        run.simulate([0, 0, 0, 0])
    assert {w.filename for w in heard} == {__file__}


@pytest.mark.skipif(native.unavailable() is not None, reason="no cc")
def test_a_warm_call_sees_a_changed_compiler(monkeypatch):
    """The kept setup is keyed by $CC and $PATH as the process has them now (read from os.environ's
    own mapping on POSIX): a warm native call is not reused once the compiler is gone."""
    from dcml.simulation import native_build

    m = model(DIFF_DRIVE)
    assert simulate(m, [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0).engine == "native"
    monkeypatch.setattr(native_build, "_PROBES", {})
    monkeypatch.setenv("CC", "/nonexistent")
    assert simulate(m, [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0).engine == "scipy"
    monkeypatch.delenv("CC")
    monkeypatch.setenv("PATH", "/nonexistent")
    assert simulate(m, [0, 0, 0], {"u_l": 1, "u_r": 2}, 1.0).engine == "scipy"
