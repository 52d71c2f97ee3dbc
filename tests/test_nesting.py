"""Deep nesting: a clear DCML107 error, quickly, never a RecursionError; ordinary depth is fine."""

from __future__ import annotations

import sys
import time

import pytest
from dcml.language import analyze
from dcml_test_helpers import assert_document_consistent, codes, model, where

N = 10_000
LIMIT_SECONDS = 5.0  # generous for slow CI machines; it takes well under a second here

DEEP = {
    "parentheses": "(" * N + "u" + ")" * N,
    "unary minus": "-" * N + "u",
    "unary plus and minus": "+-" * (N // 2) + "u",
    "power chain": "^".join(["u"] * N),
    "function calls": "sin(" * N + "u" + ")" * N,
    "mixed": "(-sin(u ^ " * (N // 4) + "u" + "))" * (N // 4),
    "parenthesised powers": "(u^" * N + "u" + ")" * N,
}


def analyse_timed(text: str):
    started = time.perf_counter()
    doc = analyze(text)
    return doc, time.perf_counter() - started


@pytest.mark.parametrize("expr", DEEP.values(), ids=DEEP.keys())
def test_ten_thousand_levels_give_one_clear_error(expr: str) -> None:
    text = model(body=f"d(x) = {expr};\nd(y) = u;", sections="ACTION : u;\nCONFIG : x, y;")
    doc, elapsed = analyse_timed(text)
    assert_document_consistent(doc)
    assert codes(doc.diagnostics) == ["DCML107"], [d.message for d in doc.diagnostics]
    (d,) = doc.diagnostics
    assert d.span.line == 3 and "nested too deeply" in d.message and "VAR" in d.message
    assert elapsed < LIMIT_SECONDS, f"{elapsed:.2f} s"
    # the model is still there, with both equations; the deep one has no expression
    (m,) = doc.models
    assert [(e.label, e.expr is None) for e in m.equations] == [("d(x)", True), ("d(y)", False)]
    assert "DCML405" not in codes(doc.diagnostics)


def test_deep_nesting_in_a_model_that_also_has_a_syntax_error() -> None:
    """The recovery path (statement by statement) refuses deep input as well."""
    text = model(body=f"d(x) = {DEEP['parentheses']};\nd(y) = u", sections="ACTION : u;\nCONFIG : x, y;")
    doc, elapsed = analyse_timed(text)
    assert sorted(codes(doc.diagnostics)) == ["DCML104", "DCML107"]
    assert elapsed < LIMIT_SECONDS


def test_deep_nesting_does_not_depend_on_the_recursion_limit() -> None:
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(200)
    try:
        doc = analyze(model(body=f"d(x) = {DEEP['unary minus']};"))
    finally:
        sys.setrecursionlimit(old)
    assert codes(doc.diagnostics) == ["DCML107"]


def test_unclosed_deep_parentheses_are_a_syntax_error() -> None:
    doc, elapsed = analyse_timed(model(body="d(x) = " + "(" * N + "u;"))
    assert [where(d)[0] for d in doc.diagnostics] == ["DCML101"]
    assert "`)`" in doc.diagnostics[0].message
    assert elapsed < LIMIT_SECONDS


def test_the_error_points_into_the_deep_expression() -> None:
    expr = "(" * 300 + "u" + ")" * 300
    text = model(body=f"d(x) = {expr};")
    (d,) = analyze(text).diagnostics
    start = text.index("(")
    assert start <= d.span.offset < d.span.end_offset <= start + len(expr)
    assert text[d.span.offset] == "(" and text[d.span.end_offset - 1] == ")"


@pytest.mark.parametrize(
    "expr",
    [
        "(" * 100 + "u" + ")" * 100,
        "-" * 100 + "u",
        "^".join(["u"] * 100),
        "sin(" * 100 + "u" + ")" * 100,
        " + ".join(["u"] * 100),
        "(-sin(u ^ " * 25 + "u" + "))" * 25,
    ],
    ids=["parentheses", "unary minus", "power chain", "function calls", "sum", "mixed"],
)
def test_nesting_of_a_hundred_is_accepted(expr: str) -> None:
    doc = analyze(model(body=f"d(x) = {expr};"))
    assert doc.diagnostics == ()
    (m,) = doc.models
    assert m.equation_for["x"].expr is not None
    assert m.equation_for["x"].expr.depth <= 256


FLAT = {
    "sum": " + ".join(["u"] * 5000),
    "sum and difference": "u" + "".join(f" {'+-'[i % 2]} u" for i in range(5000)),
    "product": " * ".join(["u"] * 5000),
    "product and quotient": "u" + "".join(f" {'*/'[i % 2]} u" for i in range(5000)),
    "sum of products": " + ".join(["u * u * 2"] * 3000),
}


@pytest.mark.parametrize("expr", FLAT.values(), ids=FLAT.keys())
def test_long_flat_sums_and_products_are_accepted(expr: str) -> None:
    """A chain of one precedence level is one level of nesting, however long (a flat sum of 300
    terms was once refused as "nested too deeply")."""
    doc = analyze(model(body=f"d(x) = {expr};"))
    assert doc.diagnostics == (), [d.message for d in doc.diagnostics]
    assert doc.models[0].equation_for["x"].expr.depth <= 3


def test_parentheses_around_a_chain_still_count() -> None:
    """Real nesting is refused as before, also when each level is a chain: `((u + u) + u) + …`."""
    expr = "(" * 300 + "u" + " + u)" * 300
    assert codes(analyze(model(body=f"d(x) = {expr};")).diagnostics) == ["DCML107"]
    expr = " - ".join(["u"] * 10) + " - (" * 300 + "u" + ")" * 300  # a right operand nests
    assert codes(analyze(model(body=f"d(x) = {expr};")).diagnostics) == ["DCML107"]
