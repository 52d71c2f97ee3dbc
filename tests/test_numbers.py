"""Numbers a model cannot compute are refused by the checker, with their place (DCML409): literals
too large for a double, and constant parts of expressions that have no finite real value."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from dcml.language import analyze
from dcml_test_helpers import clean_env, codes, model, position, where


def at(text: str, needle: str) -> tuple[int, int]:
    """1-based line and column of `needle` in `text`."""
    line, column = position(text, text.index(needle))
    return line + 1, column + 1


REFUSED = [
    ("1e400", "a literal too large"),
    ("-1e400", "a negative literal too large"),
    ("asin(2)", "no real value"),
    ("acos(-1.5)", "no real value"),
    ("sqrt(-1)", "no real value"),
    ("log(0)", "no real value"),
    ("log(-2)", "no real value"),
    ("(-8) ^ (1 / 3)", "no real value"),
    ("pow(-8, 1 / 3)", "no real value"),
    ("0 ^ -1", "zero to a negative power"),
    ("exp(1000)", "too large"),
    ("cosh(800)", "too large"),
    ("1e308 * 10", "too large"),
    ("10 ^ 400", "too large"),
    ("1 / (2 - 2)", "divides by zero"),
    ("log(pi - pi)", "pi cancels out"),
]


@pytest.mark.parametrize("expr", [r[0] for r in REFUSED], ids=[f"{r[0]} ({r[1]})" for r in REFUSED])
def test_constant_expressions_without_a_finite_value_are_refused(expr: str) -> None:
    text = model(body=f"d(x) = {expr} * u;")  # first, so that it is a constant part: `u * 1e308 * 10` is not
    found = analyze(text).diagnostics
    assert codes(found) == ["DCML409"], [(*where(d), d.message) for d in found]
    (d,) = found
    shown = expr.lstrip("-") if expr.startswith("-1e") else expr
    assert (d.span.line + 1, d.span.column + 1) == at(text, shown)
    assert f"`{shown}`" in d.message
    assert "write a smaller number" in d.message or "finite real number" in d.message  # the fix
    assert d.is_error


@pytest.mark.parametrize(
    "decl",
    ["big = 1e999", "big = -1e999", "big = 2e308"],
)
def test_a_constant_out_of_range_is_refused_where_it_is_declared(decl: str) -> None:
    text = model(sections=f"ACTION : u;\nCONST : {decl};\nCONFIG : x;", body="d(x) = u * big;")
    (d,) = analyze(text).diagnostics
    assert (d.code, d.span.line + 1, d.span.column + 1) == ("DCML409", 3, 9)
    number = decl.split(" = ")[1]
    assert f"`{number}`" in d.message and "`big`" in d.message and "write a smaller number" in d.message


def test_constants_are_folded_through_declared_constants() -> None:
    text = model(sections="ACTION : u;\nCONST : k = 2, g = 1e300;\nCONFIG : x;", body="d(x) = u * asin(k) + g * g;")
    found = analyze(text).diagnostics
    assert [where(d) for d in found] == [("DCML409", *at(text, "asin(k)")), ("DCML409", *at(text, "g * g"))]
    assert "`asin` takes x in [-1, 1]" in found[0].message


def test_one_report_per_failing_part() -> None:
    text = model(body="d(x) = u * (1 + asin(2) * 3 - sqrt(-1));")
    found = analyze(text).diagnostics
    assert [where(d) for d in found] == [("DCML409", *at(text, "asin(2)")), ("DCML409", *at(text, "sqrt(-1)"))]


@pytest.mark.parametrize(
    "expr",
    [
        "asin(u)",
        "sqrt(u - 2)",
        "log(u)",
        "u ^ (1 / 3)",
        "(-8) ^ 2",
        "(-8) ^ -1",
        "1e308",
        "1e-400",
        "2 ^ 0.5",
        "asin(1)",
        "sqrt(0)",
        "exp(700)",
        "atan2(0, 0)",
        "tan(pi / 2)",
    ],
)
def test_computable_expressions_are_accepted(expr: str) -> None:
    assert analyze(model(body=f"d(x) = u * {expr};")).diagnostics == ()


def test_a_literal_division_by_zero_stays_a_warning() -> None:
    assert codes(analyze(model(body="d(x) = u * (1 / 0);")).diagnostics) == ["DCML505"]


def test_a_long_flat_sum_of_constants_is_folded_without_recursion() -> None:
    text = model(body="d(x) = u * (" + " + ".join(["1e305"] * 5000) + ");")
    found = analyze(text).diagnostics
    assert codes(found) == ["DCML409"] and "too large" in found[0].message


def test_generate_refuses_with_the_place(tmp_path: Path) -> None:
    """The symptom: `1e400` passed the checker and `generate` refused it without a location, and a
    constant `1e999` generated the name `inf`."""
    source = tmp_path / "m.dcml"
    source.write_text(
        model(sections="ACTION : u;\nCONST : big = 1e999;\nCONFIG : x;", body="d(x) = u * big * 1e400;"),
        encoding="utf-8",
    )
    proc = subprocess.run(
        [sys.executable, "-m", "dcml.cli.check", str(source)], capture_output=True, text=True, env=clean_env()
    )
    assert proc.returncode == 1
    assert f"{source}:3:9: error DCML409" in proc.stdout and f"{source}:5:18: error DCML409" in proc.stdout
