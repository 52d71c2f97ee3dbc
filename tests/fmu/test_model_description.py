"""modelDescription.xml, written for both FMI versions by one table-driven writer: the text of a small model
is the golden text the version-specific writers wrote (tests/fmu/golden, made by the code before the two
were merged), and for every exportable example the FMI 2 variables say what the FMI 3 ones say."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import dcml
import pytest
from dcml.codegen.emitter import system_of
from dcml.fmu import model_description, variables

from .conftest import exportable, models

GOLDEN = Path(__file__).resolve().parent / "golden"
TYPES = {"Real": "Float64", "Integer": "Int32"}


def _xml(model, fmi: int) -> str:
    table = variables.table(model, system_of(model), cs=True)
    return model_description.description(
        table,
        fmi=fmi,
        kinds=("me", "cs"),
        name=model.name,
        identifier=model.name,
        doc="doc",
        token="{token}",
        tool="dcml",
        sources=(f"{model.name}.c", f"dcml_fmi{fmi}.c"),
    )


@pytest.mark.parametrize("fmi", [3, 2])
def test_the_written_text_is_the_golden_text(fmi):
    (model,) = dcml.load(str(GOLDEN / "cart.dcml")).models
    assert _xml(model, fmi) == (GOLDEN / f"cart-fmi{fmi}.xml").read_text()


@pytest.mark.parametrize("key", exportable(), ids="-".join)
def test_fmi2_variables_say_what_fmi3_variables_say(key):
    model = models()[key]
    three = ET.fromstring(_xml(model, 3).encode())
    two = ET.fromstring(_xml(model, 2).encode())
    v3 = [v for v in three.find("ModelVariables") if v.get("causality") != "independent"]
    v2 = list(two.find("ModelVariables"))
    assert len(v2) == len(v3) > 0
    vr_of_index = {str(i + 1): v.get("valueReference") for i, v in enumerate(v2)}
    for a, b in zip(v3, v2, strict=True):
        (typed,) = list(b)
        assert TYPES[typed.tag] == a.tag
        merged = {**b.attrib, **typed.attrib}
        if "derivative" in merged:
            merged["derivative"] = vr_of_index[merged["derivative"]]
        assert merged == a.attrib
    assert [u.get("valueReference") for u in three.find("ModelStructure") if u.tag == "Output"] == [
        vr_of_index[u.get("index")] for u in two.find("ModelStructure/Outputs")
    ]
