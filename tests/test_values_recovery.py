"""Error recovery inside defaults, limits and `periodic`: one clear error at the broken part, and
the rest of the model (its other declarations, with their values, and its equations) still analysed."""

from __future__ import annotations

import pytest
from dcml.language import analyze
from dcml_test_helpers import find, position

HEAD = "BEGIN M\nACTION : u;\n"
TAIL = "CONFIG : x, theta periodic;\nd(x) = u * L * r;\nd(theta) = u;\nEND;\n"

# (the broken PARAM line, where the error is (the text it starts at), a message fragment)
BROKEN = [
    ("PARAM : L = , r = 0.05 in [0.01, 0.2];\n", "= ,", "expected the default value of `L` after `=`"),
    ("PARAM : L, r = 0.05 in [0.01,;\n", "in [0.01,", "the limits of `r` are incomplete: write them as `r in"),
    ("PARAM : L, r = 0.05 in 0.01, 0.2;\n", "in 0.01", "expected `[` after `in`"),
    ("PARAM : L, r = 0.05 in [0.01 0.2];\n", "0.2]", "unexpected number `0.2` in the limits of `r`"),
    ("PARAM : L, r = 0.05 in [0.01, 0.2] periodic;\n", "periodic;", "`name = default periodic in [lower, upper]`"),
    ("PARAM : L, r in [0, 1] = 0.05;\n", "= 0.05", "`=` after the limits of `r`"),
]


@pytest.mark.parametrize(("line", "at", "fragment"), BROKEN, ids=[b[1] for b in BROKEN])
def test_one_error_at_the_broken_part_and_the_rest_analysed(line: str, at: str, fragment: str) -> None:
    text = HEAD + line + TAIL
    doc = analyze(text)
    (error,) = doc.errors
    assert (error.code, error.span.line, error.span.column) == ("DCML101", *position(text, find(text, at)))
    assert fragment in error.message
    m = doc.models[0]
    assert [p.name for p in m.params] == ["L", "r"]
    assert [c.name for c in m.configs] == ["x", "theta"] and m.symbols["theta"].periodic
    assert [e.label for e in m.equations] == ["d(x)", "d(theta)"] and all(e.expr for e in m.equations)


def test_a_broken_declaration_keeps_the_intact_ones_values() -> None:
    text = HEAD + "PARAM : L = , r = 0.05 in [0.01, 0.2];\n" + TAIL
    m = analyze(text).models[0]
    assert m.symbols["r"].default_value == 0.05 and m.symbols["r"].range == (0.01, 0.2)
    assert m.symbols["L"].default is None


@pytest.mark.parametrize("ending", ["", ";"], ids=["newline", "semicolon"])
def test_incomplete_limits_before_the_next_section(ending: str) -> None:
    """`v in [1,` then the next section on the next line: the section is not taken for a name."""
    text = f"BEGIN M\nACTION : v in [1,{ending}\nCONFIG : x;\nd(x) = v;\nEND;\n"
    doc = analyze(text)
    (error,) = doc.errors
    assert (error.span.line, error.span.column) == (1, 11)
    assert error.message == "the limits of `v` are incomplete: write them as `v in [lower, upper]`"
    assert [c.name for c in doc.models[0].configs] == ["x"]


def test_periodic_in_without_limits_before_an_equation() -> None:
    text = "BEGIN M\nACTION : u;\nCONFIG : theta periodic in\nd(theta) = u;\nEND;\n"
    doc = analyze(text)
    (error,) = doc.errors
    assert (error.code, error.span.line, error.span.column) == ("DCML101", 2, 24)
    assert error.message == (
        "expected `[` after `in`: write the limits of `theta` as `theta periodic in [lower, upper)`, or remove `in`"
    )
    m = doc.models[0]
    assert m.symbols["theta"].periodic and [e.label for e in m.equations] == ["d(theta)"]


def test_missing_comma_after_a_default_is_repaired() -> None:
    text = "BEGIN M\nACTION : u;\nPARAM : L = 1 r = 2;\nCONFIG : x;\nd(x) = u * L * r;\nEND;\n"
    doc = analyze(text)
    (error,) = doc.errors
    assert error.message == "missing `,` between `1` and `r` in the PARAM list"
    assert doc.models[0].param_defaults == (1.0, 2.0)


def test_missing_comma_after_limits_is_repaired() -> None:
    text = "BEGIN M\nACTION : u in [0, 1] w;\nCONFIG : x;\nd(x) = u * w;\nEND;\n"
    doc = analyze(text)
    (error,) = doc.errors
    assert error.message == "missing `,` between `]` and `w` in the ACTION list"
    assert doc.models[0].action_bounds == ((0.0, 1.0), (float("-inf"), float("inf")))
