"""Hostile numbers and shapes in simulation inputs: each is one line naming the culprit, never a
traceback, a hang or unbounded memory (issue 20, items 7 to 9)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from dcml import scenario as S
from dcml.simulation import Actions, SimulationError, exprs, native, simulate

from .models import DIFF_DRIVE, model
from .test_scenario import DRIVE, EXAMPLES, edit, error, write

ENGINES = ["scipy", pytest.param("native", marks=pytest.mark.skipif(native.unavailable() is not None, reason="no C"))]
X0 = {"x": 0.0, "y": 0.0, "theta": 0.0}
#: 1,200 summed terms: the parser reads the chain as one level; a recursive walker did not
LONG_SUM = " + ".join(["0.001"] * 600 + ["0.001 * t"] * 600)


# -- 1,200 summed terms -----------------------------------------------------------------------------
def test_a_sum_of_1200_terms_is_evaluated_and_printed_to_c_without_recursion():
    tree = exprs.parse(LONG_SUM)
    value = exprs.evaluator(tree, lambda name: ("t",))(2.0, (), ())
    assert value == pytest.approx(0.6 + 1.2, rel=1e-12)
    expected = 0.0
    for term in [0.001] * 600 + [0.001 * 2.0] * 600:  # left to right, as the chain groups it
        expected += term
    assert value == expected
    c = exprs.to_c(tree, lambda name: ("t",))
    assert c.count("(") == 1 + 600  # the sum's own, and each product's: no nesting of the chain
    assert c.startswith("(0.001 + 0.001 + ") and c.endswith(" + (0.001 * t))")


def test_a_chain_keeps_its_grouping_and_order():
    for text, value in (("8 - 2 - 1", 5.0), ("8 - (2 - 1)", 7.0), ("8 / 2 / 2", 2.0), ("1 + 2 * 3 - 4 / 2", 5.0)):
        assert exprs.evaluate(exprs.parse(text), {}) == value
    assert exprs.to_c(exprs.parse("a1 - (b1 - c1) + d1 * g1 / h1"), lambda n: ("value", 1.0)) == (
        "(1.0 - (1.0 - 1.0) + (1.0 * 1.0 / 1.0))"
    )


@pytest.mark.parametrize("engine", ENGINES)
def test_an_action_of_1200_summed_terms_simulates(engine):
    m = model(DIFF_DRIVE)
    run = simulate(m, X0, {"u_l": LONG_SUM, "u_r": LONG_SUM}, 1.0, outputs=0.5, engine=engine)
    assert run.u[-1][0] == pytest.approx(0.6 + 0.6, rel=1e-12)
    assert math.isfinite(run.final["x"])


# -- numbers that are not finite, and an action that is not ---------------------------------------------
def test_a_literal_beyond_the_doubles_is_named():
    with pytest.raises(exprs.ExpressionError, match=r"the number 1e999 is not finite"):
        exprs.parse("1e999 * t")


def test_an_infinite_literal_in_a_scenario_names_the_action(tmp_path):
    message = error(tmp_path, edit(DRIVE, "u_l = 1", 'u_l = "1e999*t"'))
    assert ": actions.u_l: `1e999*t`: the number 1e999 is not finite" in message


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("text", ["0/0", "sqrt(-1) + t", "log(t)"])
def test_an_action_that_is_not_finite_at_the_start_is_named_not_the_model(engine, text):
    m = model(DIFF_DRIVE)
    with pytest.raises(SimulationError) as caught:
        simulate(m, X0, {"u_l": text, "u_r": 1.0}, 1.0, engine=engine)
    message = caught.value.message
    assert message.startswith(f"the action `u_l` = `{text}` is ") and "at t=0" in message
    assert "not a finite number" in message and "singular" not in message


@pytest.mark.parametrize("engine", ENGINES)
def test_an_action_that_becomes_infinite_later_is_named(engine):
    m = model(DIFF_DRIVE)
    schedule = [(0.5, {"u_l": 1.0, "u_r": 1.0}), (math.inf, {"u_l": "1 / (t - t)", "u_r": 1.0})]
    with pytest.raises(SimulationError) as caught:
        simulate(m, X0, schedule, 1.0, engine=engine)
    assert f"{engine}: the action `u_l` = `1 / (t - t)` is " in caught.value.message
    assert "at t=0.5" in caught.value.message


def test_the_cli_names_the_action_of_0_over_0(tmp_path):
    path = write(tmp_path, edit(DRIVE, "u_l = 1", 'u_l = "0/0"'))
    result = subprocess.run(
        [sys.executable, "-m", "dcml.cli.main", "simulate", "--scenario", str(path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 1
    (line,) = result.stderr.splitlines()
    assert line.startswith("dcml simulate: error: the action `u_l` = `0/0` is nan at t=0")


# -- deeply nested TOML ---------------------------------------------------------------------------
@pytest.mark.parametrize("value", ["[" * 3000 + "]" * 3000, "{a = " * 3000 + "1" + "}" * 3000])
def test_a_deeply_nested_scenario_is_one_error(tmp_path, value):
    path = tmp_path / "deep.toml"
    path.write_text(DRIVE + f"\n[params]\nL = {value}\n", encoding="utf-8")
    with pytest.raises(S.ScenarioError) as caught:
        S.read(path)
    assert caught.value.message.startswith(f"{path}: nested too deeply to read")


# -- a scenario for a model that is not the one the editor runs -------------------------------------------
def _job(tmp_path: Path, scenario: Path, kind: str) -> bytes:
    text = (EXAMPLES / "differential-drive.dcml").read_text(encoding="utf-8")
    path = tmp_path / "differential-drive.dcml"
    path.write_text(text, encoding="utf-8")
    job = {"kind": kind, "uri": path.as_uri(), "path": str(path), "text": text, "model": "DifferentialDrive"}
    return (json.dumps({**job, "scenario": str(scenario), "at": None, "outDir": str(tmp_path / "out")}) + "\n").encode()


@pytest.mark.parametrize("kind", ["simulate", "plan"])
def test_the_motion_job_says_the_scenario_names_a_model_that_does_not_exist(tmp_path, kind):
    """A plan-only scenario naming `Nope` was run on the lens's model: "t_end missing" (simulate),
    or planned for the wrong model (plan)."""
    text = (EXAMPLES / "differential-drive-plan.toml").read_text(encoding="utf-8")
    text = text.replace('file = "differential-drive.dcml"', 'file = "differential-drive.dcml"\nname = "Nope"')
    scenario = tmp_path / "s.toml"
    scenario.write_text(text, encoding="utf-8")
    child = subprocess.Popen(
        [sys.executable, "-m", "dcml.jobs.motion_child"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    child.stdin.write(_job(tmp_path, scenario, kind))
    child.stdin.flush()
    messages = []
    while not messages or not ({"result", "error"} & messages[-1].keys()):
        messages.append(json.loads(child.stdout.readline()))
    child.stdin.close()
    child.wait(60)
    error_ = messages[-1]["error"]
    assert error_["kind"] == "scenario"
    assert error_["message"] == (
        f"{scenario}: model.name: `Nope` is no model of the document (the document's models: DifferentialDrive), "
        'not `DifferentialDrive`; write name = "DifferentialDrive"'
    )
    assert "t_end" not in error_["message"]
    assert not (tmp_path / "out").exists()


def test_actions_parse_keeps_the_culprits_name():
    with pytest.raises(SimulationError, match=r"`u_l` = `1e999`: the number 1e999 is not finite"):
        Actions.parse(model(DIFF_DRIVE), {"u_l": "1e999", "u_r": 0.0})


# -- bounded runs: t_end, outputs, steps ---------------------------------------------------------------
def test_t_end_beyond_the_resolution_of_time_is_refused(tmp_path):
    message = error(tmp_path, edit(DRIVE, "t_end = 5", "t_end = 1e300"))
    assert ": simulation.t_end: 1e+300 s is later than 1e+09 s" in message
    with pytest.raises(SimulationError, match=r"t_end=1e\+300 is later than 1e\+09 s"):
        simulate(model(DIFF_DRIVE), X0, {"u_l": 4.0, "u_r": 6.0}, 1e300)


def _fresh(tag: str):
    """The drive, its text unique to the test (no setup or library kept from another test)."""
    return model(DIFF_DRIVE.replace("END;", f"// {tag}\nEND;"))


@pytest.mark.parametrize("engine", ENGINES)
def test_every_solver_step_as_an_output_is_bounded(monkeypatch, engine):
    """t_end = 1e300 without an output step grew to gigabytes (native) or ran on (SciPy)."""
    from dcml.simulation import inputs, scipy_engine

    for where in (inputs, native, scipy_engine):
        monkeypatch.setattr(where, "MAX_OUTPUTS", 2000, raising=False)
    with pytest.raises(SimulationError) as caught:
        simulate(_fresh(f"outputs {engine}"), X0, {"u_l": 4.0, "u_r": 6.0}, 1e9, engine=engine)
    message = caught.value.message
    assert message.startswith(f"{engine}: more than 2,000 outputs by t=") and "of t_end=1e+09" in message
    assert "give an output step" in message


@pytest.mark.parametrize("engine", ENGINES)
def test_the_steps_between_outputs_are_bounded(monkeypatch, engine):
    from dcml.simulation import inputs, scipy_engine

    for where in (inputs, native, scipy_engine):
        monkeypatch.setattr(where, "MAX_STEPS", 3000, raising=False)
    with pytest.raises(SimulationError) as caught:
        simulate(_fresh(f"steps {engine}"), X0, {"u_l": 4.0, "u_r": 6.0}, 1e9, outputs=1e8, engine=engine)
    assert caught.value.message.startswith(f"{engine}: 3,000 steps reached only t=")


@pytest.mark.parametrize(("states", "steps"), [(1, 10**11 + 1), (10**6, 10**5 + 1), (10**12, 1)])
def test_more_state_steps_than_one_call_takes_is_refused_before_work_starts(states, steps):
    """Before: 10^12 steps ran for hours, 10^12 states tried to allocate them (every input bounded, SPEC §13)."""
    import numpy as np
    from dcml.simulation import propagate

    X0 = np.broadcast_to(np.zeros(3), (states, 3))  # no memory of its own
    with pytest.raises(SimulationError) as caught:
        propagate(model(DIFF_DRIVE), X0, [1.0, 2.0], 0.01, steps)
    assert f"{states:,} states × {steps:,} steps is {states * steps:,} state-steps" in caught.value.message
    assert "split the states or the steps over several calls" in caught.value.message


def test_a_trajectory_larger_than_the_machine_says_how_much_it_needs():
    from dcml.simulation import propagate

    with pytest.raises(SimulationError) as caught:
        propagate(model(DIFF_DRIVE), [[0.0, 0.0, 0.0]], [1.0, 2.0], 0.01, 10**11, trajectory=True)
    message = caught.value.message
    assert message.startswith("trajectory=True needs 2.4 TB for (1, 100,000,000,001, 3) doubles, more than")
    assert "trajectory=False" in message


PROPAGATE = """
import sys
import dcml
from dcml.simulation import propagate
model = dcml.load(sys.argv[1]).model("DifferentialDrive")
propagate(model, [[0.0, 0.0, 0.0]], [[1.0, 2.0]], 0.01, 10**11, engine=sys.argv[2])
"""


@pytest.mark.parametrize("engine", ["numpy", ENGINES[1]])
def test_ctrl_c_stops_a_propagate_of_10_to_the_11_steps(tmp_path, engine):
    """Before: the native path was one C call, and Ctrl-C waited for its end (minutes)."""
    import signal
    import time

    child = subprocess.Popen(
        [sys.executable, "-c", PROPAGATE, str(EXAMPLES / "differential-drive.dcml"), engine],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        time.sleep(8)  # imported, compiled, stepping
        assert child.poll() is None
        child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=60)
    finally:
        child.kill()
    assert err.rstrip().endswith("KeyboardInterrupt"), err
