"""A start is bound by the core's binder (`dcml.language.values`) whichever way it comes: a
scenario's [initial] and `simulate`'s x0 are refused by one rule in one wording (each in its own
frame: `initial.theta: …`, `x0: …`), a given algebraic start agrees by one rule (a periodic
configuration up to whole periods of its range), a computed start is said to be computed."""

from __future__ import annotations

import math
import textwrap

import dcml
import pytest
from dcml import scenario as S
from dcml.simulation import SimulationError, limits, simulate

from .models import LIMITED_CAR as CAR

#: `s` is computed and periodic with a period of 1, not 2π: at a = 1 it is 0.25.
SPIN = """
BEGIN Spin
ACTION : w;
CONFIG : a, s periodic in [0, 1);
d(a) = w;
s = a / 4;
END;
"""

# `h` is computed with limits: at a = 0.6 it is sin(0.6) = 0.564…, outside [-0.5, 0.5].
ARM = """
BEGIN Arm
ACTION : w in [-1, 1];
CONFIG : a, h in [-0.5, 0.5];
d(a) = w;
h = sin(a);
END;
"""


def model(text: str):
    return dcml.loads(text).models[0]


def scenario_error(folder, text: str, initial: dict[str, float], actions: dict[str, float]) -> str:
    """The message of binding a scenario of `text` with these [initial] and [actions]."""
    (folder / "m.dcml").write_text(text, encoding="utf-8")
    rows = "\n".join(f"{k} = {v!r}" for k, v in initial.items())
    acts = "\n".join(f"{k} = {v!r}" for k, v in actions.items())
    path = folder / "s.toml"
    path.write_text(
        textwrap.dedent(f'[model]\nfile = "m.dcml"\n[initial]\n{rows}\n[actions]\n{acts}\n[simulation]\nt_end = 1\n'),
        encoding="utf-8",
    )
    scenario = S.read(path)
    with pytest.raises(S.ScenarioError) as caught:
        S.bind_simulation(scenario, S.choose_model(scenario, list(dcml.load(folder / "m.dcml").models), "m.dcml"))
    return caught.value.message.split("s.toml: ", 1)[1]


def simulate_error(text: str, x0, actions, engine: str = "scipy") -> SimulationError:
    with pytest.raises(SimulationError) as caught:
        simulate(model(text), x0, actions, 1.0, engine=engine)
    return caught.value


def bind_spin(folder, s: float) -> dict[str, float]:
    (folder / "m.dcml").write_text(SPIN, encoding="utf-8")
    path = folder / "s.toml"
    path.write_text(
        f'[model]\nfile = "m.dcml"\n[initial]\na = 1\ns = {s!r}\n[actions]\nw = 0\n[simulation]\nt_end = 1\n'
    )
    scenario = S.read(path)
    return S.bind_simulation(scenario, S.choose_model(scenario, list(dcml.load(path.parent / "m.dcml").models), "m"))


# -- a given algebraic start: one rule --------------------------------------------------------------
def test_a_periodic_algebraic_start_agrees_up_to_whole_periods_of_its_range(tmp_path):
    """0.25 + 1 is 0.25 on a circle of period 1; 0.25 + 2π is not (the scenario's rule was 2π)."""
    assert bind_spin(tmp_path, 1.25).algebraic["s"] == pytest.approx(0.25)
    assert simulate(model(SPIN), {"a": 1.0, "s": 1.25}, {"w": 0}, 1.0, engine="scipy")["s"][0] == pytest.approx(0.25)
    off = 0.25 + 2 * math.pi
    with pytest.raises(S.ScenarioError) as caught:
        bind_spin(tmp_path, off)
    problem = f"{off!r} disagrees with 0.25, the value Spin's equation for `s` gives from the other configurations"
    fix = "leave `s` out (it is computed), or change the configurations it is computed from"
    assert caught.value.message.endswith(f"s.toml: initial.s: {problem}; {fix}")
    error = simulate_error(SPIN, {"a": 1.0, "s": off}, {"w": 0})
    assert error.message == f"x0: {problem}; {fix}"
    assert error.equation == "s" and error.time == 0.0 and error.state["a"] == 1.0


# -- a missing start: the binder's words -----------------------------------------------------------
@pytest.mark.parametrize("engine", ["scipy", "native"])
def test_a_missing_start_is_refused_in_the_binders_words(tmp_path, engine):
    problem = "missing: the start value of every differential configuration is needed"
    assert simulate_error(CAR, {"x": 0, "y": 0, "phi": 0}, {"v": 0, "w": 0}, engine).message == (
        f"x0: {problem}; give `theta` a value"
    )
    assert scenario_error(tmp_path, CAR, {"x": 0, "y": 0, "phi": 0}, {"v": 0, "w": 0}) == (
        f"initial.theta: {problem}; give it: [initial] theta = 0 (or --x0 theta=0)"
    )


# -- limits: one rule, a computed start said so ----------------------------------------------------
@pytest.mark.parametrize("engine", ["scipy", "native"])
def test_a_computed_start_outside_its_limits_is_worded_as_computed_everywhere(tmp_path, engine):
    problem = "the computed 0.5646424733950354 is outside the limits [-0.5, 0.5] of `h`"
    fix = "start inside them (or change the limits in the model)"
    assert simulate_error(ARM, {"a": 0.6}, {"w": 0}, engine).message == f"x0: {problem}; {fix}"
    assert scenario_error(tmp_path, ARM, {"a": 0.6}, {"w": 0}) == f"initial: {problem}; {fix}"
    # given (and agreeing), it is the start's own value
    given = simulate_error(ARM, {"a": 0.6, "h": math.sin(0.6)}, {"w": 0}, engine).message
    assert given == f"x0: {problem.removeprefix('the computed ')}; {fix}"


def test_a_constant_action_outside_its_limits_is_one_problem_everywhere(tmp_path):
    problem = "0.9 is outside the limits [-0.8, 0.8] of the action `v`"
    start = {"x": 0, "y": 0, "theta": 0, "phi": 0}
    assert simulate_error(CAR, start, {"v": 0.9, "w": 0}).message == (
        f"actions: {problem}; give a value inside them (or change the limits in the model)"
    )
    assert scenario_error(tmp_path, CAR, start, {"v": 0.9, "w": 0}) == (
        f"actions.v: {problem}; give a value inside them (or change the limits in the model)"
    )


def test_on_limit_is_checked_once_per_call(monkeypatch):
    calls = []
    check = limits.check_policy

    def counted(on_limit):
        calls.append(on_limit)
        return check(on_limit)

    monkeypatch.setattr(limits, "check_policy", counted)
    simulate(model(CAR + "\n"), {"x": 0, "y": 0, "theta": 0, "phi": 0}, {"v": 0.1, "w": 0}, 0.1, engine="scipy")
    assert calls == ["stop"]
    with pytest.raises(SimulationError, match=r"on_limit=\['stop'\]: choose one of"):
        simulate(model(CAR), {"x": 0, "y": 0, "theta": 0, "phi": 0}, {"v": 0.1, "w": 0}, 0.1, on_limit=["stop"])


# -- a singular start: a structured reason ---------------------------------------------------------
SINGULAR = "BEGIN Sing\nACTION : w;\nCONFIG : a;\nd(a) = w + 1 / a;\nEND;\n"


def test_a_singular_start_has_a_structured_cause():
    from dcml.simulation.diagnose import diagnose
    from dcml.simulation.inputs import template

    problem = template(
        model(SINGULAR), {"w": 0.0}, 1.0, params=None, method="RK45", rtol=1e-8, atol=1e-10, outputs=None
    ).at({"a": 0.0})
    assert diagnose(problem, 0.0, [1.0], "nonfinite", u=[math.nan]).cause == "action"
    found = diagnose(problem, 0.0, [0.0], "nonfinite", u=[0.0])
    assert (found.cause, found.equation) == ("equation", "d(a)")
    assert found.text.startswith("the equation `d(a)` gives inf at t=0 (a=0); the model is singular there")


@pytest.mark.parametrize("engine", ["scipy", "native"])
def test_a_singular_start_is_worded_by_its_cause(engine):
    error = simulate_error(SINGULAR, {"a": 1.0}, {"w": "0/0"}, engine)
    assert error.message.startswith("the action `w` = `0/0` is nan at t=0 (a=1), not a finite number")
    error = simulate_error(SINGULAR, {"a": 0.0}, {"w": 0}, engine)
    assert error.message.startswith("the initial state is singular: the equation `d(a)` gives inf at t=0 (a=0)")
    assert error.equation == "d(a)" and error.time == 0.0 and error.state == {"a": 0.0}
