"""Out-of-range values set through the FMI API return fmi3Error / fmi2Error with a logged message naming
the value, its limits and what is kept; the instance goes on with its previous value (no crash). And the
refusals of what an FMU cannot be: a model without configurations, a name FMI gives its own variable."""

from __future__ import annotations

import pytest
from dcml import fmu
from dcml.language import analyze
from fmpy.fmi1 import FMICallException

from .fmu_runs import _Instance

#: One worker builds the FMUs once for every test here (`conftest.builds`) rather than each worker again.
pytestmark = pytest.mark.xdist_group("fmu")

BART = ("bart.dcml", "Bart")


@pytest.mark.parametrize("kind", ["me", "cs"])
@pytest.mark.parametrize("fmi", [3, 2])
def test_out_of_range_values_are_refused_and_logged(builds, fmi, kind):
    built = builds.get(BART, fmi)
    messages: list[str] = []
    inst = _Instance(built.folder, fmi, kind, messages)
    for name, value, said in (
        ("tt_wheel_radius", 2.0, "parameter tt_wheel_radius = 2 is out of its limits [0.01, 0.5]; it keeps 0.1"),
        ("tt_wheel_radius", float("nan"), "parameter tt_wheel_radius = nan is out of its limits"),
        ("left_f_s", 11.0, "action left_f_s = 11 is out of its limits [-10, 10]; it keeps 0"),
        ("x_front", float("inf"), "configuration x_front = inf is not finite"),
        ("cs.rtol", 0.0, "cs.rtol = 0 is out of range (0 < cs.rtol < 1)"),
    ):
        with pytest.raises(FMICallException) as raised:
            inst.set({name: value})
        assert raised.value.status == 3  # fmi3Error, fmi2Error
        assert said in messages[-1]
    assert inst.get(["tt_wheel_radius", "left_f_s", "x_front"]) == [0.1, 0.0, 0.0]
    with pytest.raises(FMICallException):
        (inst.fmu.setInt32 if fmi == 3 else inst.fmu.setInteger)([inst.vr["cs.solver"]], [3])
    assert "cs.solver = 3 is out of range" in messages[-1]
    inst.set({"tt_wheel_radius": 0.2, "left_f_s": 1.0, "x_front": 0.25, "x_rear": -0.25})  # in range: taken
    inst.initialize()
    assert inst.get(["tt_wheel_radius", "left_f_s"]) == [0.2, 1.0]
    if kind == "cs":
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
        assert inst.get(["x_front"])[0] > 0.25
        with pytest.raises(FMICallException):
            inst.fmu.doStep(currentCommunicationPoint=0.1, communicationStepSize=-1.0)
        assert "communication step size -1" in messages[-1]
    inst.free()


def test_a_singular_state_fails_the_step_with_a_logged_message(builds):
    """BART's units on one point: the rate of its heading (an algebraic configuration) is 0/0, and the
    native runtime stops there, as `dcml simulate` does."""
    messages: list[str] = []
    inst = _Instance(builds.get(BART, 3).folder, 3, "cs", messages)
    inst.initialize()
    with pytest.raises(FMICallException):
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
    assert messages[-1] == "Dormand-Prince step from t = 0: f or an action is not finite"
    inst.free()


def _model(text: str):
    return analyze(text).models[0]


def test_a_model_fmi_cannot_take_is_refused_with_the_reason():
    with pytest.raises(fmu.ExportError, match="`time` is FMI's name of the independent variable; rename it"):
        fmu.export(_model("BEGIN Clock\nACTION : rate;\nCONFIG : time;\nd(time) = rate;\nEND;\n"))
    with pytest.raises(fmu.ExportError, match="has no default, and an FMU's parameters need a start value"):
        fmu.export(_model("BEGIN Drive\nACTION : v;\nPARAM : k;\nCONFIG : x;\nd(x) = k * v;\nEND;\n"))


def test_a_doc_comment_with_characters_xml_cannot_hold_still_validates(tmp_path):
    from fmpy.validation import validate_fmu

    text = 'BEGIN Drift\nACTION : /** speed \x01 <&"> */ v;\nCONFIG : x;\nd(x) = v;\nEND;\n'
    exported = fmu.export(_model(text))
    path = tmp_path / exported.name
    path.write_bytes(exported.data)
    assert validate_fmu(str(path)) == []
    assert "description='speed U+0001 &lt;&amp;\"&gt;'" in exported.model_description
    from dcml.fmu.model_description import quoteattr

    assert quoteattr("a\x01b\udc80c") == '"abc"'  # what XML cannot hold, left out


def test_an_rk4_step_too_small_for_the_communication_step_is_refused(builds):
    messages: list[str] = []
    inst = _Instance(builds.get(BART, 2).folder, 2, "cs", messages)
    inst.set({"x_front": 0.25, "x_rear": -0.25, "cs.step": 1e-300})
    inst.fmu.setInteger([inst.vr["cs.solver"]], [2])
    inst.initialize()
    with pytest.raises(FMICallException):
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
    assert messages[-1].startswith("RK4: 1e+300 steps of cs.step = 1e-300 in a communication step of 1 (at most")
    inst.free()


@pytest.mark.parametrize("fmi", [3, 2])
def test_the_shared_core_refuses_a_foreign_token_a_bad_tolerance_and_wrong_state_counts(builds, fmi, monkeypatch):
    """What dcml_fmu_core.c checks for both versions, each through the version's own call and status."""
    import ctypes

    from . import fmu_runs

    built = builds.get(("unicycle.dcml", "Unicycle"), fmi)
    messages: list[str] = []
    inst = _Instance(built.folder, fmi, "me", messages)
    with pytest.raises(FMICallException) as raised:
        inst.initialize(tolerance=2.0)
    assert raised.value.status == 3
    assert messages[-1] == "tolerance 2 is out of range: give a relative tolerance in (0, 1)"
    inst.initialize()
    two = (ctypes.c_double * 2)()
    with pytest.raises(FMICallException):
        (inst.fmu.getContinuousStateDerivatives if fmi == 3 else inst.fmu.getDerivatives)(two, 2)
    assert messages[-1] == "2 derivatives asked for; the model has 3 states"
    with pytest.raises(FMICallException):
        inst.fmu.getNominalsOfContinuousStates(two, 2)
    assert messages[-1] == "nominals of another number of states: this FMU does not provide it"
    three = (ctypes.c_double * 3)()
    inst.fmu.getNominalsOfContinuousStates(three, 3)
    assert list(three) == [1.0, 1.0, 1.0]
    inst.free()

    read = fmu_runs.read_model_description

    def foreign(folder):
        md = read(folder)
        md.guid = "{00000000-0000-0000-0000-000000000000}"
        return md

    monkeypatch.setattr(fmu_runs, "read_model_description", foreign)
    messages.clear()
    with pytest.raises(Exception, match="Failed to instantiate"):
        _Instance(built.folder, fmi, "me", messages)
    word = "instantiation token" if fmi == 3 else "GUID"
    assert messages[-1].startswith(f"{word} {{00000000-0000-0000-0000-000000000000}} is not this FMU's (")
    assert messages[-1].endswith("): the binary and the model description differ")
