"""Defaults, limits and `periodic` in the editor services, in process (no server): completion after a
declared name and inside a default or a limit, hover, semantic tokens, rename, and the quick fixes
that edit declarations."""

from __future__ import annotations

import pytest
from dcml.language import analyze
from dcml.language.grammar import driver
from dcml.language.services import completion, context, fixes, highlight, hover, navigation, signature
from dcml.language.services.highlight import TokenType

Place = context.Place

VALUES = """BEGIN Cart
ACTION : v in [-1, 1], w;
PARAM : L = 2 * pi, r = 0.05 in [0.01, vmax], m;
CONST : vmax = 3;
CONFIG : x, theta periodic, psi periodic in [0, 2 * pi), phi in [-vmax, vmax];
d(x) = v * cos(theta) / L * r * m;
d(theta) = w;
d(psi) = w;
d(phi) = v;
END;
"""


def ctx_at_end(text: str) -> context.CursorContext:
    return context.context_at(analyze(text), len(text))


def labels_at_end(text: str) -> list[str]:
    return [c.label for c in completion.completions(analyze(text), len(text))]


def apply(text: str, edits) -> str:
    for edit in sorted(edits, key=lambda e: e.start, reverse=True):
        text = text[: edit.start] + edit.text + text[edit.end :]
    return text


def test_in_and_periodic_are_the_grammars_contextual_keywords():
    """The services read the two words as the parser does; they are its `%declare`d terminals."""
    assert set(driver().contextual) == set(context._CONTEXTUAL) == {"in", "periodic"}


# -- where the cursor is ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("body", "place", "follows"),
    [
        ("ACTION : v ", Place.DECLARED, ("=", "periodic", "in")),
        ("ACTION : v, ", Place.DECLARATION, ()),
        ("PARAM : L = ", Place.VALUE, ()),
        ("PARAM : L = 2 * ", Place.VALUE, ()),
        ("PARAM : L = 2.5 ", Place.DECLARED, ("periodic", "in")),
        ("PARAM : L = atan2(1, 2) ", Place.DECLARED, ("periodic", "in")),
        ("PARAM : L = 2.5 in ", Place.NOTHING, ()),
        ("PARAM : L = 2.5 in [", Place.VALUE, ()),
        ("PARAM : L = 2.5 in [0, ", Place.VALUE, ()),
        ("PARAM : L = 2.5 in [0, (1 + ", Place.VALUE, ()),
        ("PARAM : L = 2.5 in [0, 1", Place.NOTHING, ()),  # in a number
        ("PARAM : L = 2.5 in [0, 1] ", Place.NOTHING, ()),
        ("PARAM : L = 2.5 in [0, 1], ", Place.DECLARATION, ()),
        ("CONFIG : th periodic ", Place.DECLARED, ("in",)),
        ("CONFIG : th periodic in [0, 2 * pi), ", Place.DECLARATION, ()),
        ("CONFIG : th periodic in [0, 2 * pi) ", Place.NOTHING, ()),
        ("CONST : g = ", Place.NOTHING, ()),  # a constant's value is a number
        ("CONST : g = 9.81 in [", Place.VALUE, ()),
        # the words stay names where a name stands: `in` and `periodic` declared, then used
        ("PARAM : in, ", Place.DECLARATION, ()),
        ("PARAM : in, periodic ", Place.DECLARED, ("=", "periodic", "in")),
        ("PARAM : periodic periodic ", Place.DECLARED, ("in",)),
        ("PARAM : L = 2 * in ", Place.DECLARED, ("periodic", "in")),
        ("PACKAGE : a ", Place.NOTHING, ()),
    ],
)
def test_places_in_a_declaration(body, place, follows):
    ctx = ctx_at_end("BEGIN X\n" + body)
    assert (ctx.place, ctx.follows) == (place, follows)


def test_the_declared_name_and_the_prefix_being_typed():
    ctx = ctx_at_end("BEGIN X\nCONFIG : x, theta per")
    assert (ctx.place, ctx.section, ctx.declared, ctx.prefix) == (Place.DECLARED, "CONFIG", "theta", "per")


def test_signature_help_inside_a_limit():
    text = "BEGIN X\nACTION : v in [0, atan2(1, "
    hint = signature.signature_at(analyze(text), len(text))
    assert hint is not None and (hint.function.name, hint.active) == ("atan2", 1)


# -- completion ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        ("ACTION : v ", ["in ["]),
        ("PARAM : L ", ["=", "in ["]),
        ("CONFIG : theta ", ["periodic", "in ["]),
        ("CONST : g = 9.81 ", []),  # limits and `periodic` do not belong on a constant
        ("VAR : k ", []),
        ("PARAM : L = 2.5 ", ["in ["]),
        ("CONFIG : theta periodic ", ["in ["]),
        ("ACTION : v in [-1, 1] ", []),
    ],
)
def test_what_may_follow_a_declared_name(body, expected):
    assert labels_at_end("BEGIN X\n" + body) == expected


def test_clause_snippets():
    def items(body: str) -> dict[str, completion.Completion]:
        text = "BEGIN X\n" + body
        return {c.label: c for c in completion.completions(analyze(text), len(text))}

    param = items("PARAM : L ")
    assert (param["="].insert_text, param["="].snippet) == ("= ", "= ${1:0}")
    assert (param["in ["].insert_text, param["in ["].snippet) == ("in [", "in [${1:lo}, ${2:hi}]")
    assert param["in ["].filter == "in"
    angle = items("CONFIG : theta periodic ")["in ["]
    assert angle.snippet == "in [${1:-pi}, ${2:pi})"  # a periodic range is half-open
    assert items("CONFIG : theta ")["periodic"].insert_text == "periodic"


def test_a_default_or_a_limit_offers_only_constants_and_functions():
    for end in ("PARAM : r = ", "PARAM : r = 0.1 in [", "ACTION : u in [-vmax, "):
        text = VALUES.replace("END;\n", "") + end
        found = labels_at_end(text)
        assert {"vmax", "pi", "e", "sin", "atan2"} <= set(found), end
        assert not {"v", "w", "L", "r", "m", "x", "theta", "d(x)"} & set(found), end


def test_an_equation_still_offers_every_name():
    text = VALUES.replace("d(phi) = v;", "d(phi) = ")
    found = set(labels_at_end(text[: text.index("d(phi) = ") + len("d(phi) = ")]))
    assert {"v", "L", "vmax", "theta", "pi", "cos"} <= found


# -- hover ----------------------------------------------------------------------------------------------


def hover_of(word: str, text: str = VALUES) -> str:
    found = hover.hover(analyze(text), text.index(word))
    assert found is not None, word
    return found.markdown


def test_hover_shows_the_default_with_its_folded_value():
    assert "- default `2 * pi` = 6.283185307" in hover_of("L = ")
    plain = hover_of("r = ")
    assert "- default `0.05`\n" in plain and "0.05` =" not in plain  # a number is not folded again


def test_hover_shows_the_limits():
    assert "- limits `[-1, 1]`" in hover_of("v in")
    assert "- limits `[0.01, vmax]` = [0.01, 3]" in hover_of("r = ")
    assert "- limits `[-vmax, vmax]` = [-3, 3]" in hover_of("phi in")
    assert "limits" not in hover_of("m;")


def test_hover_shows_periodic_and_its_range():
    assert "- periodic: wraps into [-π, π)" in hover_of("theta periodic")
    psi = hover_of("psi periodic")
    assert "- limits `[0, 2 * pi)` = [0, 6.283185307)" in psi
    assert "- periodic: wraps into [0, 6.283185307)" in psi
    assert "periodic" not in hover_of("x, theta")


def test_hover_on_a_name_used_in_a_limit():
    text = VALUES
    found = hover.hover(analyze(text), text.index("vmax]"))
    assert found is not None and found.markdown.startswith("**constant** `vmax` = 3")
    assert "used 3 times" in found.markdown  # the limits read it


def test_hover_on_an_algebraic_configuration_with_limits():
    text = "BEGIN A\nACTION : u;\nCONFIG : x, y in [0, 1];\nd(x) = u;\ny = x;\nEND;\n"
    assert "a validity constraint" in hover_of("y in", text)


def test_model_hover_lists_the_defaults():
    model = hover_of("Cart")
    assert "- parameters p (3): `L` = 6.283185307, `r` = 0.05, `m`" in model
    assert "- actions u (2): `v` in [-1, 1], `w`" in model
    assert "`theta` (periodic)" in model and "`x`," in model


# -- semantic tokens ---------------------------------------------------------------------------------


def classified(text: str) -> list[tuple[str, TokenType]]:
    return [(text[o : o + n], TokenType(k)) for o, n, k, _ in highlight.semantic_tokens(analyze(text))]


def test_contextual_keywords_are_keywords_only_where_they_are_keywords():
    text = (
        "BEGIN K\nACTION : in in [-1, 1];\nPARAM : periodic = 2;\nCONFIG : x periodic;\nd(x) = in * periodic;\nEND;\n"
    )
    assert analyze(text).diagnostics == ()
    words = [(w, k) for w, k in classified(text) if w in ("in", "periodic")]
    assert words == [
        ("in", TokenType.ACTION),
        ("in", TokenType.KEYWORD),
        ("periodic", TokenType.PARAMETER),
        ("periodic", TokenType.KEYWORD),
        ("in", TokenType.ACTION),
        ("periodic", TokenType.PARAMETER),
    ]


def test_names_and_numbers_in_defaults_and_limits_are_classified():
    found = classified(VALUES)
    line = VALUES.index("PARAM")
    tokens = highlight.semantic_tokens(analyze(VALUES), line, VALUES.index("\n", line))
    kinds = [(VALUES[o : o + n], TokenType(k)) for o, n, k, _ in tokens]
    assert kinds == [
        ("PARAM", TokenType.KEYWORD),
        ("L", TokenType.PARAMETER),
        ("2", TokenType.NUMBER),
        ("pi", TokenType.CONSTANT),
        ("r", TokenType.PARAMETER),
        ("0.05", TokenType.NUMBER),
        ("in", TokenType.KEYWORD),
        ("0.01", TokenType.NUMBER),
        ("vmax", TokenType.CONSTANT),
        ("m", TokenType.PARAMETER),
    ]
    assert ("periodic", TokenType.KEYWORD) in found


# -- rename --------------------------------------------------------------------------------------------


def test_renaming_a_constant_renames_it_in_defaults_and_limits():
    text = VALUES.replace("L = 2 * pi", "L = 2 * vmax")
    document = analyze(text)
    spans = navigation.rename(document, text.index("vmax = 3"), "top")
    assert len(spans) == 5  # declared once, read by a default and three limits
    renamed = text
    for span in sorted(spans, key=lambda s: s.offset, reverse=True):
        renamed = renamed[: span.offset] + "top" + renamed[span.end_offset :]
    assert "vmax" not in renamed
    after = analyze(renamed).models[0]
    before = document.models[0]
    assert after.diagnostics == ()
    assert (after.param_defaults, after.action_bounds, after.config_bounds) == (
        before.param_defaults,
        before.action_bounds,
        before.config_bounds,
    )


def test_references_of_a_constant_include_its_uses_in_limits():
    document = analyze(VALUES)
    refs = navigation.references(document, VALUES.index("vmax]"), include_declaration=False)
    assert [VALUES[s.offset : s.end_offset] for s in refs] == ["vmax"] * 3


# -- quick fixes --------------------------------------------------------------------------------------


def test_mark_periodic_puts_the_word_after_the_name_before_the_limits():
    text = "BEGIN P\nACTION : w;\nCONFIG : theta, psi in [0, 2 * pi];\nd(theta) = w;\nd(psi) = w;\nEND;\n"
    document = analyze(text)
    model = document.models[0]
    theta = fixes.mark_periodic(document, model, model.symbols["theta"])
    assert theta.title == "Mark `theta` periodic"
    psi = fixes.mark_periodic(document, model, model.symbols["psi"])
    assert "CONFIG : theta periodic, psi periodic in [0, 2 * pi];" in apply(apply(text, psi.edits), theta.edits)
    assert [d.periodic for d in analyze(apply(text, theta.edits)).models[0].configs] == [True, False]


def test_removing_an_unused_parameter_takes_its_default_and_limits():
    text = "BEGIN U\nACTION : u;\nPARAM : L = 2.5 in [1, 3], r = 1 in [0, 2];\nCONFIG : x;\nd(x) = u * r;\nEND;\n"
    document = analyze(text)
    (diag,) = [d for d in document.diagnostics if d.data.get("name") == "L"]
    (fix,) = fixes.fixes_for(document, diag)
    assert "PARAM : r = 1 in [0, 2];" in apply(text, fix.edits)
    last = text.replace("u * r", "u * L")
    document = analyze(last)
    (diag,) = [d for d in document.diagnostics if d.data.get("name") == "r"]
    (fix,) = fixes.fixes_for(document, diag)
    assert "PARAM : L = 2.5 in [1, 3];" in apply(last, fix.edits)


def test_the_angle_hint_offers_to_mark_it_periodic():
    text = "BEGIN U\nACTION : v in [-1, 1], w;\nCONFIG : x, theta;\nd(x) = v * cos(theta);\nd(theta) = w;\nEND;\n"
    document = analyze(text)
    (diag,) = [d for d in document.diagnostics if d.code == "DCML707"]
    (fix,) = fixes.fixes_for(document, diag)
    assert fix.preferred and fix.diagnostic is diag
    fixed = apply(text, fix.edits)
    assert "CONFIG : x, theta periodic;" in fixed
    assert [d.code for d in analyze(fixed).diagnostics] == []


def test_a_configuration_with_limits_gets_no_periodic_hint():
    """A bounded steering angle read only through tan: limits say it must not wrap."""
    text = (
        "BEGIN Car\nACTION : v in [-1, 1], w;\nCONFIG : x, phi in [-0.6, 0.6];\n"
        "d(x) = v * tan(phi);\nd(phi) = w;\nEND;\n"
    )
    document = analyze(text)
    assert [d.code for d in document.diagnostics] == []
    assert not any("periodic" in f.title for f in fixes.fixes(document, 0, len(text)))


@pytest.mark.parametrize(
    ("declared", "fixed"),
    [
        ("phi periodic in [-0.6, 0.6)", "phi in [-0.6, 0.6]"),
        ("phi periodic in [-0.6, 0.6]", "phi in [-0.6, 0.6]"),
        ("phi /* steering */ periodic in [-lim, lim)", "phi /* steering */ in [-lim, lim]"),
    ],
)
def test_a_periodic_range_short_of_a_full_turn_is_fixed_by_removing_periodic(declared: str, fixed: str):
    text = (
        f"BEGIN Car\nACTION : v in [-1, 1], w;\nCONST : lim = 0.6;\nCONFIG : x, {declared};\n"
        "d(x) = v * tan(phi);\nd(phi) = w * lim;\nEND;\n"
    )
    document = analyze(text)
    (diag,) = document.diagnostics
    assert diag.code == "DCML709"
    (fix,) = fixes.fixes_for(document, diag)
    assert fix.preferred and fix.diagnostic is diag
    assert fix.title == "Remove `periodic`: limit `phi` instead of wrapping it"
    after = apply(text, fix.edits)
    assert f"CONFIG : x, {fixed};" in after
    assert analyze(after).diagnostics == ()


def test_an_undeclared_name_in_a_limit_can_only_be_declared_a_constant():
    text = "BEGIN U\nACTION : v in [-vmax, vmax];\nCONFIG : x;\nd(x) = v;\nEND;\n"
    document = analyze(text)
    diag = next(d for d in document.diagnostics if d.code == "DCML302")
    assert [f.title for f in fixes.fixes_for(document, diag)] == ["Declare `vmax` as constant (CONST)"]
    fixed = apply(text, fixes.fixes_for(document, diag)[0].edits)
    assert "CONST : vmax = 0;" in fixed
    assert labels_at_end("BEGIN U\nACTION : v in [-vmax, vmax];\nCONFIG : x;\nd(x) = v;\nCONST : ") == ["vmax"]
    assert labels_at_end("BEGIN U\nACTION : v in [-vmax, vmax];\nCONFIG : x;\nd(x) = v;\nPARAM : ") == []


def test_hover_on_the_contextual_keywords():
    text = "BEGIN K\nACTION : in in [-1, 1];\nCONFIG : x periodic;\nd(x) = in;\nEND;\n"
    document = analyze(text)
    keyword = hover.hover(document, text.index("in [") + 1)
    assert keyword is not None and keyword.markdown.startswith("**in** — gives limits")
    assert hover.hover(document, text.index("periodic")).markdown.startswith("**periodic** — marks a configuration")
    name = hover.hover(document, text.index("in in"))
    assert name is not None and name.markdown.startswith("**action** `in`")
    assert hover.hover(document, text.index("in;")).markdown.startswith("**action** `in`")


def test_model_hover_counts_each_severity_as_the_diagnostics_show_it():
    """An info (DCML707) is counted as an info, not as "1 warning"; an unused action is a warning."""
    text = "BEGIN Turn\nACTION : v in [-1, 1], w, spare;\nCONFIG : x, theta;\n"
    text += "d(x) = v * cos(theta);\nd(theta) = w;\nEND;\n"
    severities = sorted(d.severity.value for d in analyze(text).models[0].diagnostics)
    assert severities == ["info", "warning"]
    model = hover_of("Turn", text)
    assert "1 warning, 1 info" in model and "2 warnings" not in model and "error" not in model
