"""Every diagnostic code: a small document each, asserting code, 1-based line and column (as
`dcml-check` prints them) and a message fragment; suggestions; clean listings; no double reports."""

from __future__ import annotations

import re
from typing import NamedTuple

import pytest
from dcml.language import CODES, Severity, analyze
from dcml_test_helpers import codes, diagnose, diagnose_bytes, example_paths, find, model, position, seed_paths, where


class Case(NamedTuple):
    id: str
    code: str
    text: str | bytes  # bytes go through `decode` first, as a file does
    line: int
    column: int
    fragment: str
    #: The codes of the whole document, when it gives more than the one under test; None: don't care.
    all_codes: tuple[str, ...] | None = ()


U_X = "ACTION : u;\nCONFIG : x;"
DEEP = "(" * 300 + "u" + ")" * 300

CASES = [
    # -- syntax ---------------------------------------------------------------------------------
    Case("unexpected-token", "DCML101", model(body="d(x) = u +;"), 4, 11, "unexpected `;` in the equation for `d(x)`"),
    Case("missing-model-name", "DCML101", "BEGIN\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n", 1, 1, "model's name"),
    Case("unterminated-comment", "DCML102", model() + "/* never closed\n", 6, 1, "`/*` is never closed"),
    Case("missing-end", "DCML103", "BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = u;\n", 4, 10, "missing `END;`"),
    Case("missing-semicolon", "DCML104", model(body="d(x) = u"), 4, 9, "expected `;` after the equation for `d(x)`"),
    Case("missing-semicolon-after-end", "DCML104", model()[:-2] + "\n", 5, 1, "expected `;` after `END`"),
    Case("stray-character", "DCML105", model(body="d(x) = u #;"), 4, 10, "stray character `#`"),
    Case("text-outside", "DCML106", "hello\n" + model(), 1, 1, "text outside a model: `hello`"),
    Case("nested-too-deeply", "DCML107", model(body=f"d(x) = {DEEP};"), 4, 8 + 300 - 257, "nested too deeply"),
    Case("no-model", "DCML108", "", 1, 1, "no model"),
    Case("only-a-comment", "DCML108", "// just a comment\n", 1, 1, "no model"),
    Case("invalid-utf8", "DCML109", b"BEGIN M\nACTION : u;\n\xff\nCONFIG : x;\nd(x) = u;\nEND;\n", 3, 1, "0xff", None),
    Case("invalid-utf8-after-bom", "DCML109", b"\xef\xbb\xbfBEGIN M\n  \xc3(", 2, 3, "0xc3", None),
    Case("non-ascii-name", "DCML110", model(sections="ACTION : u;\nCONFIG : θ;", body="d(θ) = u;"), 3, 10, "`θ`"),
    # -- structure ------------------------------------------------------------------------------
    Case("duplicate-model", "DCML201", model("M") + model("M"), 6, 7, "already defined on line 1"),
    Case(
        "duplicate-section",
        "DCML202",
        model(body="d(x) = u * w;", sections="ACTION : u;\nACTION : w;\nCONFIG : x;"),
        3,
        1,
        "second ACTION section",
    ),
    Case("missing-action", "DCML203", model(body="d(x) = 1;", sections="CONFIG : x;"), 1, 7, "no ACTION section"),
    Case(
        "missing-config",
        "DCML204",
        model(sections="ACTION : u;"),
        1,
        7,
        "no CONFIG section",
        ("DCML204", "DCML302"),
    ),
    Case("no-equations", "DCML205", model(body=""), 1, 7, "has no equations", ("DCML205", "DCML405", "DCML501")),
    Case("empty-list", "DCML206", model(body="d(x) = 1;", sections="ACTION : ;\nCONFIG : x;"), 2, 1, "list is empty"),
    Case("out-of-order", "DCML207", model(sections="CONFIG : x;\nACTION : u;"), 3, 1, "should come before"),
    # -- names ----------------------------------------------------------------------------------
    Case("duplicate-name", "DCML301", model(sections="ACTION : u, u;\nCONFIG : x;"), 2, 13, "already declared"),
    Case(
        "undeclared",
        "DCML302",
        model(body="d(theta) = u * thetta;", sections="ACTION : u;\nCONFIG : theta;"),
        4,
        16,
        "`thetta` is not declared; did you mean `theta`?",
    ),
    Case("redeclared-constant", "DCML303", model(sections="ACTION : u, pi;\nCONFIG : x;"), 2, 13, "predefined"),
    Case("redeclared-function", "DCML304", model(sections="ACTION : u, sin;\nCONFIG : x;"), 2, 13, "built-in function"),
    Case("d-as-name", "DCML305", model(sections="ACTION : u, d;\nCONFIG : x;"), 2, 13, "`d` is reserved"),
    Case(
        "keyword-as-name",
        "DCML305",
        model(body="d(x) = u * a;", sections="ACTION : u;\nPARAM : a, END;\nCONFIG : x;"),
        3,
        12,
        "`END` is a reserved word",
    ),
    Case(
        "unknown-function", "DCML306", model(body="d(x) = son(u);"), 4, 8, "unknown function `son`; did you mean `sin`?"
    ),
    Case("argument-count", "DCML307", model(body="d(x) = atan2(u);"), 4, 8, "`atan2` takes 2 arguments"),
    Case("function-as-value", "DCML308", model(body="d(x) = u * sin;"), 4, 12, "`sin` is a function"),
    Case("value-called", "DCML309", model(body="d(x) = u(1);"), 4, 8, "`u` is an action, not a function"),
    # -- equations ------------------------------------------------------------------------------
    Case("derivative-of-action", "DCML401", model(body="d(x) = u;\nd(u) = x;"), 5, 3, "only configuration variables"),
    Case("assign-action", "DCML402", model(body="d(x) = u;\nu = x;"), 5, 1, "`u` is an action"),
    Case(
        "assign-parameter",
        "DCML403",
        model(body="d(x) = u * p;\np = 1;", sections="ACTION : u;\nPARAM : p;\nCONFIG : x;"),
        6,
        1,
        "`p` is a parameter",
    ),
    Case(
        "assign-constant",
        "DCML404",
        model(body="d(x) = u * c;\nc = 1;", sections="ACTION : u;\nCONST : c = 2;\nCONFIG : x;"),
        6,
        1,
        "`c` is a constant",
    ),
    Case("assign-pi", "DCML404", model(body="d(x) = u;\npi = 3;"), 5, 1, "`pi` is a predefined constant"),
    Case(
        "config-without-equation",
        "DCML405",
        model(sections="ACTION : u;\nCONFIG : x, y;"),
        3,
        13,
        "configuration `y` has no equation",
    ),
    Case("two-equations", "DCML406", model(body="d(x) = u;\nd(x) = 2 * u;"), 5, 3, "already has an equation"),
    Case("algebraic-and-differential", "DCML406", model(body="x = u;\nd(x) = u;"), 5, 3, "(`x = …`)"),
    Case(
        "var-never-defined",
        "DCML407",
        model(body="d(x) = u * k;", sections=U_X + "\nVAR : k;"),
        4,
        7,
        "variable `k` is never defined",
    ),
    Case(
        "cycle",
        "DCML408",
        model(body="a = b;\nb = a;\nd(x) = u * a;", sections=U_X + "\nVAR : a, b;"),
        5,
        1,
        "dependency cycle: `a` → `b` → `a`",
    ),
    Case(
        "cycle-through-derivative",
        "DCML408",
        model(body="d(x) = u * d(x);"),
        4,
        3,
        "dependency cycle: `d(x)` → `d(x)`",
    ),
    Case("no-real-value", "DCML409", model(body="d(x) = u * asin(2);"), 4, 12, "`asin(2)` has no real value"),
    Case("number-out-of-range", "DCML409", model(body="d(x) = u * 1e400;"), 4, 12, "`1e400` is out of range"),
    # -- warnings -------------------------------------------------------------------------------
    Case(
        "unused-action", "DCML501", model(sections="ACTION : u, w;\nCONFIG : x;"), 2, 13, "action `w` is declared but"
    ),
    Case("unused-parameter", "DCML502", model(sections="ACTION : u;\nPARAM : p;\nCONFIG : x;"), 3, 9, "parameter `p`"),
    Case(
        "unused-constant", "DCML503", model(sections="ACTION : u;\nCONST : c = 1;\nCONFIG : x;"), 3, 9, "constant `c`"
    ),
    Case("unused-var", "DCML504", model(body="k = u;\nd(x) = u;", sections=U_X + "\nVAR : k;"), 4, 7, "variable `k`"),
    Case("division-by-zero", "DCML505", model(body="d(x) = u / 0;"), 4, 12, "division by zero"),
    Case("division-by-zero-decimal", "DCML505", model(body="d(x) = u / 0.0e3;"), 4, 12, "division by zero"),
    # -- values (defaults, limits, angles) ------------------------------------------------------
    Case("limits-reversed", "DCML701", model(sections="ACTION : u in [1, -1];\nCONFIG : x;"), 2, 12, "not below"),
    Case(
        "default-outside",
        "DCML702",
        model(body="d(x) = u * k;", sections="ACTION : u;\nPARAM : k = 3 in [0, 1];\nCONFIG : x;"),
        3,
        13,
        "the default of `k` (3) is outside its limits [0, 1]",
    ),
    Case(
        "default-not-constant",
        "DCML703",
        model(body="d(x) = u * k * L;", sections="ACTION : u;\nPARAM : k = L, L;\nCONFIG : x;"),
        3,
        13,
        "the default of `k` reads `L`, a parameter",
    ),
    Case("periodic-action", "DCML704", model(sections="ACTION : u periodic;\nCONFIG : x;"), 2, 12, "`periodic`"),
    Case("default-on-action", "DCML705", model(sections="ACTION : u = 1;\nCONFIG : x;"), 2, 14, "only parameters"),
    Case(
        "limits-on-variable",
        "DCML706",
        model(body="k = u;\nd(x) = k;", sections=U_X + "\nVAR : k in [0, 1];"),
        4,
        9,
        "`k` is a variable: limits are for",
    ),
    Case(
        "angle-not-periodic",
        "DCML707",
        model(body="d(x) = u;\nd(t) = cos(t);", sections="ACTION : u in [0, 1];\nCONFIG : x, t;"),
        3,
        13,
        "mark it `t periodic`",
    ),
    Case("half-open-not-periodic", "DCML708", model(sections="ACTION : u in [0, 1);\nCONFIG : x;"), 2, 20, "`]`"),
    Case(
        "periodic-not-a-full-turn",
        "DCML709",
        model(body="d(x) = u;", sections="ACTION : u;\nCONFIG : x periodic in [-0.6, 0.6);"),
        3,
        12,
        "period 1.2",
    ),
]

EXERCISED = {case.code for case in CASES}


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_code(case: Case) -> None:
    found = diagnose_bytes(case.text) if isinstance(case.text, bytes) else diagnose(case.text)
    matching = [d for d in found if d.code == case.code]
    assert matching, f"no {case.code} in {[(*where(d), d.message) for d in found]}"
    first = matching[0]
    assert where(first) == (case.code, case.line, case.column), first
    assert case.fragment in first.message
    assert first.severity == CODES[case.code].severity
    if case.all_codes is not None:
        assert sorted(codes(found)) == sorted(case.all_codes or (case.code,)), [(*where(d), d.message) for d in found]


@pytest.mark.parametrize("code", sorted(CODES))
def test_every_code_has_a_test(code: str) -> None:
    exercised = EXERCISED | {"DCML601"}  # test_dcml601_… below: reported by code generation, per target
    assert code in exercised, f"{code} ({CODES[code].title}) has no test in CASES"


def test_dcml601_a_name_the_target_cannot_use() -> None:
    """Reported by code generation for the chosen target, not by `analyze` (the name is fine in DCML)."""
    from dcml import codegen

    document = analyze("BEGIN M\nPACKAGE : robots.new.models;\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n")
    assert not document.diagnostics
    (found,) = codegen.target_diagnostics(document.model(), "java")
    assert (found.code, found.span.line + 1, found.span.column + 1) == ("DCML601", 2, 1)
    assert "`new` is a Java keyword" in found.message
    assert found.severity is CODES["DCML601"].severity is Severity.ERROR
    assert codegen.target_diagnostics(document.model(), "python") == []


def test_code_table_is_grouped_by_area() -> None:
    areas = {
        "1": "syntax",
        "2": "structure",
        "3": "names",
        "4": "equations",
        "5": "warnings",
        "6": "targets",
        "7": "values",
    }
    for key, code in CODES.items():
        assert key == code.code and re.fullmatch(r"DCML[1-7]\d\d", key), key
        assert code.area == areas[key[4]], key
        assert code.title
        assert (code.severity is Severity.WARNING) == (code.area == "warnings" or key in ("DCML207", "DCML709")), key
        assert (code.severity is Severity.INFO) == (key == "DCML707"), key


# -- suggestions --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "code", "suggestion"),
    [
        (model(body="d(theta) = u * thetta;", sections="ACTION : u;\nCONFIG : theta;"), "DCML302", "theta"),
        (model(body="d(Theta) = u * theta;", sections="ACTION : u;\nCONFIG : Theta;"), "DCML302", "Theta"),
        (model(body="d(x) = u * pii;"), "DCML302", "pi"),
        (model(body="d(x) = u;\nd(xx) = u;", sections="ACTION : u;\nCONFIG : x, xy;"), "DCML302", "x"),
        (model(body="d(x) = son(u);"), "DCML306", "sin"),
        (model(body="d(x) = Cos(u);"), "DCML306", "cos"),
        (model(body="d(x) = sqr(u);"), "DCML306", "sqrt"),
        (model(body="d(x) = hypo(u, u);"), "DCML306", "hypot"),
    ],
)
def test_did_you_mean(text: str, code: str, suggestion: str) -> None:
    found = [d for d in diagnose(text) if d.code == code]
    assert len(found) == 1, found
    assert found[0].message.endswith(f"did you mean `{suggestion}`?")
    assert found[0].data["suggestion"] == suggestion


@pytest.mark.parametrize(
    ("body", "code"), [("d(x) = u * zzqq;", "DCML302"), ("d(x) = frobnicate(u);", "DCML306")], ids=["name", "function"]
)
def test_no_suggestion_when_nothing_is_close(body: str, code: str) -> None:
    (d,) = diagnose(model(body=body))
    assert d.code == code
    assert "did you mean" not in d.message
    assert d.data["suggestion"] is None


def test_undeclared_target_suggests_a_declared_name_only() -> None:
    (d,) = diagnose(model(body="d(x) = u;\nd(yy) = u;\nd(y) = u;", sections="ACTION : u;\nCONFIG : x, yy;"))
    assert where(d) == ("DCML302", 6, 3)
    assert d.data["suggestion"] == "yy" and d.data["derivative"] is True


# -- clean documents ----------------------------------------------------------------------------


@pytest.mark.parametrize("path", seed_paths(), ids=lambda p: p.name)
def test_seed_listings_give_no_diagnostics(path) -> None:
    doc = analyze(path.read_text(encoding="utf-8"))
    assert doc.diagnostics == ()
    assert len(doc.models) == 1 and not doc.models[0].has_errors


@pytest.mark.parametrize("path", example_paths(), ids=lambda p: p.name)
def test_examples_give_no_diagnostics(path) -> None:
    doc = analyze(path.read_text(encoding="utf-8"))
    assert [(*where(d), d.message) for d in doc.diagnostics] == []
    assert doc.models


# -- one mistake, one diagnostic ----------------------------------------------------------------

ONE_MISTAKE = [
    ("missing `;` after an equation", model(body="d(x) = u\nd(y) = u;", sections="ACTION : u;\nCONFIG : x, y;"), 104),
    ("missing `;` after a list", model(sections="ACTION : u\nCONFIG : x;"), 104),
    ("missing `;` after END", model()[:-2] + "\n" + model("N"), 104),
    ("missing `)`", model(body="d(x) = (u;"), 101),
    ("missing operand", model(body="d(x) = u * ;"), 101),
    ("doubled operator", model(body="d(x) = u * * u;"), 101),
    ("missing `:`", model(sections="ACTION u;\nCONFIG : x;"), 101),
    ("missing `=` after d(x)", model(body="d(x) u;"), 101),
    ("`:=` for `=`", model(body="d(x) := u;"), 101),
    ("unterminated comment inside a model", model(body="d(x) = u; /* to do"), 102),
    ("missing END; before BEGIN", model()[:-5] + model("N"), 103),
    ("stray character", model(body="d(x) = u $;"), 105),
    ("keyword as a name", model(sections="ACTION : u, CONFIG;\nCONFIG : x;"), 305),
    ("undeclared name once", model(body="d(x) = u * q;"), 302),
]


@pytest.mark.parametrize(("label", "text", "number"), ONE_MISTAKE, ids=[m[0] for m in ONE_MISTAKE])
def test_one_mistake_gives_one_diagnostic(label: str, text: str, number: int) -> None:
    found = diagnose(text)
    assert codes(found) == [f"DCML{number}"], [(*where(d), d.message) for d in found]


def test_an_undeclared_name_used_twice_gives_one_diagnostic_per_use() -> None:
    text = model(body="d(x) = q * u + q;")
    found = diagnose(text)
    assert [where(d) for d in found] == [("DCML302", 4, 8), ("DCML302", 4, 16)]
    assert [(d.span.offset, d.span.end_offset) for d in found] == [
        (find(text, "q"), find(text, "q") + 1),
        (find(text, "q", 1), find(text, "q", 1) + 1),
    ]


def test_an_unknown_function_called_in_two_equations_gives_two_diagnostics() -> None:
    text = model(body="d(x) = foo(u);\nd(y) = foo(u);", sections="ACTION : u;\nCONFIG : x, y;")
    assert [where(d) for d in diagnose(text)] == [("DCML306", 4, 8), ("DCML306", 5, 8)]


def test_each_duplicate_model_is_reported_once() -> None:
    text = model("M") + model("N") + model("M") + model("M")
    found = diagnose(text)
    assert [where(d) for d in found] == [("DCML201", 11, 7), ("DCML201", 16, 7)]
    assert all("line 1" in d.message for d in found)


def test_a_broken_model_does_not_hide_the_errors_of_the_next() -> None:
    text = model("A", body="d(x) = u +;") + model("B", body="d(x) = q * u;")
    assert [where(d) for d in diagnose(text)] == [("DCML101", 4, 11), ("DCML302", 9, 8)]


@pytest.mark.parametrize(
    "body", ["d(x) = u +;", "d(x) = (u;", "d(x) = u u u;", "d(x) = ,;", "d(x) = sin(u,;", "d(x) = 1 = 2;"]
)
def test_syntax_messages_use_words_not_token_names(body: str) -> None:
    for d in diagnose(model(body=body)):
        assert not re.search(r"\b(SEMI|LPAR|RPAR|COMMA|EQUAL|NAME|NUMBER|DERIV|STAR|SLASH|CARET|\$END)\b", d.message), d
        assert "expected" in d.message or d.code != "DCML101"


def test_diagnostics_are_sorted_by_position() -> None:
    text = model("A", body="d(x) = q;\nd(x) = u;") + "junk\n" + model("B", body="d(x) = u / 0;")
    found = diagnose(text)
    assert [d.span.offset for d in found] == sorted(d.span.offset for d in found)
    assert codes(found) == ["DCML302", "DCML406", "DCML106", "DCML505"]
    assert position(text, found[2].span.offset) == (found[2].span.line, found[2].span.column) == (6, 0)
