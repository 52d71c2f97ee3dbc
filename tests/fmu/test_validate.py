"""Every example model's FMU passes `fmpy validate` (FMI 3 and 2, Model Exchange and Co-Simulation in
one archive, and each interface alone); the models that cannot be exported are refused with the reason."""

from __future__ import annotations

import zipfile

import pytest
from dcml import fmu
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from .conftest import exportable, models, refused

#: One worker builds the FMUs once for every test here (`conftest.builds`) rather than each worker again.
pytestmark = pytest.mark.xdist_group("fmu")


@pytest.mark.parametrize("fmi", [3, 2])
@pytest.mark.parametrize("key", exportable(), ids="-".join)
def test_every_example_fmu_validates(builds, key, fmi):
    built = builds.get(key, fmi)
    assert validate_fmu(str(built.path)) == []
    description = read_model_description(str(built.path))
    assert description.modelExchange is not None and description.coSimulation is not None
    names = {v.name for v in description.modelVariables}
    model = models()[key]
    assert {c.name for c in model.configs} | {a.name for a in model.actions} | {p.name for p in model.params} <= names
    platform = "binaries/x86_64-linux/" if fmi == 3 else "binaries/linux64/"
    with zipfile.ZipFile(built.path) as z:
        files = z.namelist()
    assert any(f.startswith(platform) and f.endswith(".so") for f in files)
    assert "sources/dcml_fmu_core.c" in files
    assert ("sources/buildDescription.xml" in files) == (fmi == 3)


@pytest.mark.parametrize("kind", ["me", "cs"])
@pytest.mark.parametrize("fmi", [3, 2])
def test_one_interface_alone_validates(builds, fmi, kind):
    built = builds.get(("bart.dcml", "Bart"), fmi, (kind,))
    assert validate_fmu(str(built.path)) == []
    description = read_model_description(str(built.path))
    assert (description.modelExchange is not None, description.coSimulation is not None) == (kind == "me", kind == "cs")


@pytest.mark.parametrize("key", refused(), ids="-".join)
def test_models_without_parameter_values_are_refused_with_the_reason(key):
    with pytest.raises(fmu.ExportError, match="no default, and an FMU's parameters need a start value"):
        fmu.export(models()[key])


def test_the_bart_description_says_what_each_variable_is(builds):
    """States and their derivatives, algebraic and wrapped outputs, inputs with the limits, tunable
    parameters with their defaults and limits, descriptions from the doc comments, no units."""
    built = builds.get(("bart.dcml", "Bart"), 3)
    description = read_model_description(str(built.path))
    by_name = {v.name: v for v in description.modelVariables}
    assert [d.variable.derivative.name for d in description.derivatives] == [
        "x_front",
        "y_front",
        "phi_front",
        "x_rear",
        "y_rear",
        "phi_rear",
    ]
    assert by_name["x"].causality == "output" and by_name["x"].initial == "calculated"
    assert (
        by_name["theta"].description
        == "Algebraic: computed from the states, wrapped into [-3.141592653589793, 3.141592653589793)"
    )
    assert by_name["phi_front"].description.startswith("Continuous state, periodic in [-3.141592653589793, 3.14")
    assert by_name["phi_front"].description.endswith("integrated unwrapped; phi_front.wrapped is its wrapped value")
    assert by_name["phi_front.wrapped"].causality == "output"
    wheel = by_name["left_f_s"]
    assert (wheel.causality, wheel.min, wheel.max) == ("input", "-10.0", "10.0")
    assert wheel.description.startswith("front unit, left wheel angular speed")
    radius = by_name["tt_wheel_radius"]
    assert (radius.causality, radius.variability, radius.start, radius.min, radius.max) == (
        "parameter",
        "tunable",
        "0.1",
        "0.01",
        "0.5",
    )
    assert all(v.declaredType is None and getattr(v, "unit", None) is None for v in description.modelVariables)
    x = next(o for o in description.outputs if o.variable.name == "x")
    assert sorted(d.name for d in x.dependencies) == ["x_front", "x_rear"]
    dphi = next(d for d in description.derivatives if d.variable.name == "der(phi_front)")
    assert sorted(d.name for d in dphi.dependencies) == ["left_f_s", "right_f_s"]


def test_an_algebraic_configuration_that_reads_an_action_depends_on_the_input(tmp_path):
    """Its output depends on the input (direct feedthrough); d project/du is not generated, so such an
    FMU says it provides no directional derivatives rather than give wrong ones."""
    from dcml.language import analyze

    text = "BEGIN Reads\nACTION : v;\nCONFIG : x, s;\nd(x) = v;\ns = x + 2 * v;\nEND;\n"
    exported = fmu.export(analyze(text).models[0])
    path = tmp_path / exported.name
    path.write_bytes(exported.data)
    assert validate_fmu(str(path)) == []
    description = read_model_description(str(path))
    assert [(o.variable.name, [d.name for d in o.dependencies]) for o in description.outputs] == [
        ("x", ["x"]),
        ("s", ["x", "v"]),
    ]
    assert description.modelExchange.providesDirectionalDerivative is False
