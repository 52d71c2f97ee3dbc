"""Error recovery: one broken statement or model does not hide the rest, and the intact
parts of a broken document are still modelled, at the right absolute positions."""

from __future__ import annotations

import time

import pytest
from dcml.language import Kind, analyze
from dcml_test_helpers import assert_document_consistent, codes, find, model, position, seed_paths, where


def absolute_decls(m) -> list[tuple[str, Kind, int, int]]:
    return [(d.name, d.kind, *position_of(m, d.span)) for d in m.declarations]


def position_of(m, span) -> tuple[int, int]:
    s = m.absolute(span)
    return s.line, s.column


def healthy(name: str, speed: str = "v") -> str:
    return (
        f"/** the {name} robot */\n"
        f"BEGIN {name}\n"
        f"ACTION : {speed}, w;\n"
        "PARAM : r;\n"
        "CONFIG : x, y, theta;\n"
        f"d(x) = r * {speed} * cos(theta);\n"
        f"d(y) = r * {speed} * sin(theta);\n"
        "d(theta) = w;\n"
        "END;\n"
    )


def assert_healthy(text: str, m, name: str, speed: str = "v") -> None:
    """Model `name` as `healthy` writes it, found in `text` at its absolute place."""
    start = find(text, f"BEGIN {name}\n")
    assert m.name == name and m.doc == f"the {name} robot" and not m.has_errors
    assert m.absolute(m.syntax.begin_span).offset == start
    expected = [
        (speed, Kind.ACTION, *position(text, find(text, f" {speed}, w;", start=start) + 1)),
        ("w", Kind.ACTION, *position(text, find(text, " w;", start=start) + 1)),
        ("r", Kind.PARAM, *position(text, find(text, "PARAM : r", start=start) + 8)),
        ("x", Kind.CONFIG, *position(text, find(text, "CONFIG : x", start=start) + 9)),
        ("y", Kind.CONFIG, *position(text, find(text, " y,", start=start) + 1)),
        ("theta", Kind.CONFIG, *position(text, find(text, " theta;", start=start) + 1)),
    ]
    assert absolute_decls(m) == expected
    assert [e.label for e in m.equations] == ["d(x)", "d(y)", "d(theta)"]
    assert all(e.expr is not None for e in m.equations)
    for eq in m.equations:
        assert position_of(m, eq.span) == position(text, find(text, f"{eq.label} =", start=start))
    # the position index answers for the model's names at their absolute offsets
    use = find(text, "cos(theta)", start=start) + 4
    hit = m.occurrence_at(use)
    assert hit is not None and hit.name == "theta" and hit.span.offset == use


def test_three_broken_models_give_three_errors_and_the_healthy_ones_are_modelled() -> None:
    text = (
        model("Broken1", body="d(x) = u +;")
        + healthy("Good1")
        + model("Broken2", body="d(x) = (u * 2;")
        + "\n// a comment between models\n"
        + healthy("Good2", "speed")
        + model("Broken3", body="d(x) = u * cos(x)")  # `;` missing before END
        + healthy("Good3")
    )
    doc = analyze(text)
    assert_document_consistent(doc)
    assert [m.name for m in doc.models] == ["Broken1", "Good1", "Broken2", "Good2", "Broken3", "Good3"]
    broken = [m for m in doc.models if m.name.startswith("Broken")]
    errors = doc.errors
    assert len(errors) >= 3
    for m in broken:  # at least one error inside each broken model, none in the healthy ones
        span = m.absolute(m.span)
        assert any(span.offset <= d.span.offset < span.end_offset for d in errors), m.name
    for m in doc.models:
        if m.name.startswith("Good"):
            span = m.absolute(m.span)
            assert not [d for d in doc.diagnostics if span.offset <= d.span.offset <= span.end_offset]
    # each broken model has one mistake, reported once: exactly three diagnostics
    assert [where(d) for d in doc.diagnostics] == [
        ("DCML101", 4, 11),
        ("DCML101", *(n + 1 for n in position(text, find(text, "(u * 2;") + 6))),
        ("DCML104", *(n + 1 for n in position(text, find(text, "cos(x)\nEND;") + 6))),
    ]
    assert_healthy(text, doc.model("Good1"), "Good1")
    assert_healthy(text, doc.model("Good2"), "Good2", "speed")
    assert_healthy(text, doc.model("Good3"), "Good3")


def test_a_broken_equation_keeps_its_target() -> None:
    for body in ("d(x) = u +;", "d(x) = sin(u;", "d(x) u;", "d(x) := u;", "x = u +;"):
        doc = analyze(model(body=body))
        (m,) = doc.models
        assert "x" in m.equation_for, body
        assert m.equation_for["x"].expr is None
        assert "DCML405" not in codes(doc.diagnostics), body  # no spurious "configuration without equation"
        assert "DCML501" not in codes(doc.diagnostics), body  # the broken expression may be where `u` is used
        assert len(doc.errors) == 1, [d.message for d in doc.diagnostics]


def test_missing_end_before_the_next_begin() -> None:
    text = model("A")[: -len("END;\n")] + "\n" + healthy("B")
    doc = analyze(text)
    (d,) = doc.diagnostics
    assert where(d) == ("DCML103", 4, 10) and "`A`" in d.message
    assert [m.name for m in doc.models] == ["A", "B"]
    assert [e.label for e in doc.model("A").equations] == ["d(x)"]
    assert_healthy(text, doc.model("B"), "B")


def test_missing_semicolon_after_end_before_the_next_begin() -> None:
    text = model("A")[:-2] + "\n" + healthy("B")
    doc = analyze(text)
    assert [where(d) for d in doc.diagnostics] == [("DCML104", 5, 1)]
    assert [m.name for m in doc.models] == ["A", "B"]
    assert_healthy(text, doc.model("B"), "B")


def test_unterminated_comment() -> None:
    # no `*/` follows (a later doc comment would close it, as in C)
    text = healthy("A") + model("B", body="d(x) = u; /* unfinished\nd(y) = u;\nEND;\n") + model("C")
    doc = analyze(text)
    (d,) = doc.diagnostics  # no second report that B lacks its `END;`: the comment swallowed it
    assert where(d) == ("DCML102", 13, 11)
    assert [m.name for m in doc.models] == ["A", "B"]  # C is inside the comment
    assert_healthy(text, doc.model("A"), "A")
    assert [e.label for e in doc.model("B").equations] == ["d(x)"]


def test_unterminated_comment_between_models() -> None:
    text = healthy("A") + "/* about B\n" + model("B")
    doc = analyze(text)
    assert [where(d) for d in doc.diagnostics] == [("DCML102", 10, 1)]
    assert [m.name for m in doc.models] == ["A"]


def test_stray_character_is_skipped_and_the_equation_kept() -> None:
    text = model(body="d(x) = u ` * 2;\nd(y) = u § ;", sections="ACTION : u;\nCONFIG : x, y;")
    doc = analyze(text)
    assert [where(d) for d in doc.diagnostics] == [("DCML105", 4, 10), ("DCML105", 5, 10)]
    assert "`§`" in doc.diagnostics[1].message
    (m,) = doc.models
    assert [(e.label, e.expr is not None) for e in m.equations] == [("d(x)", True), ("d(y)", True)]


def test_control_characters_are_stray_and_shown_readably() -> None:
    doc = analyze(model(body="d(x) = u \x07;"))
    (d,) = doc.diagnostics
    assert where(d) == ("DCML105", 4, 10) and "`\\x07`" in d.message


def test_text_outside_models() -> None:
    text = "header text\n" + healthy("A") + "  42 ;\n" + healthy("B") + "trailer"
    doc = analyze(text)
    assert [where(d) for d in doc.diagnostics] == [("DCML106", 1, 1), ("DCML106", 11, 3), ("DCML106", 21, 1)]
    assert "`42 ;`" in doc.diagnostics[1].message
    assert_healthy(text, doc.model("A"), "A")
    assert_healthy(text, doc.model("B"), "B")


def test_keyword_as_name() -> None:
    text = model(body="d(x) = u * a;", sections="ACTION : u;\nPARAM : a, END;\nCONFIG : x;")
    doc = analyze(text)
    (d,) = doc.diagnostics
    assert where(d) == ("DCML305", 3, 12) and "`END`" in d.message
    (m,) = doc.models
    assert [(x.name, x.kind) for x in m.declarations] == [("u", Kind.ACTION), ("a", Kind.PARAM), ("x", Kind.CONFIG)]
    assert m.syntax.end_span is not None and position_of(m, m.syntax.end_span) == (5, 0)


@pytest.mark.parametrize("keyword", ["BEGIN", "END", "CONFIG", "VAR", "PACKAGE"])
def test_every_keyword_as_name_is_one_error(keyword: str) -> None:
    text = model(sections=f"ACTION : u, {keyword};\nCONFIG : x;") + healthy("Next")
    doc = analyze(text)
    assert [where(d) for d in doc.diagnostics] == [("DCML305", 2, 13)]
    assert [m.name for m in doc.models] == ["M", "Next"]
    assert_healthy(text, doc.model("Next"), "Next")


def test_missing_semicolon_is_repaired_and_both_equations_kept() -> None:
    text = model(body="d(x) = u * cos(x)\nd(y) = u * sin(x);", sections="ACTION : u;\nCONFIG : x, y;")
    doc = analyze(text)
    (d,) = doc.diagnostics
    assert where(d) == ("DCML104", 4, 18)
    (m,) = doc.models
    assert [e.label for e in m.equations] == ["d(x)", "d(y)"]
    assert all(e.expr is not None for e in m.equations)
    assert [e.label for e in m.order] == ["d(x)", "d(y)"]
    assert position_of(m, m.equations[1].span) == (4, 0)


def test_missing_semicolon_after_a_list_is_repaired() -> None:
    doc = analyze(model(sections="ACTION : u, w\nPARAM : p\nCONFIG : x;", body="d(x) = u * w * p;"))
    assert [where(d) for d in doc.diagnostics] == [("DCML104", 2, 14), ("DCML104", 3, 10)]
    assert [x.name for x in doc.models[0].declarations] == ["u", "w", "p", "x"]


def test_positions_after_a_broken_model_are_absolute() -> None:
    broken = "BEGIN Broken\nACTION : u;;; ((\nCONFIG x\nd(x) = ;\n\t\tEND\n"
    text = "\n\n" + broken + "   " + healthy("After")  # the healthy model starts mid-line
    doc = analyze(text)
    assert_document_consistent(doc)
    after = doc.model("After")
    assert_healthy(text, after, "After")
    begin = after.absolute(after.syntax.begin_span)
    assert (begin.line, begin.column) == position(text, find(text, "BEGIN After"))
    assert after.origin.offset == find(text, "   /** the After")  # the origin is the start of that line


def test_a_model_without_name_still_yields_declarations() -> None:
    doc = analyze("BEGIN\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n" + healthy("B"))
    assert [where(d) for d in doc.diagnostics] == [("DCML101", 1, 1)]
    assert [m.name for m in doc.models] == ["", "B"]
    assert [x.name for x in doc.models[0].declarations] == ["u", "x"]


def test_junk_after_end_semicolon_in_the_same_line_is_outside_the_model() -> None:
    text = model() + "END;\n" + healthy("B")
    doc = analyze(text)
    assert [where(d) for d in doc.diagnostics] == [("DCML106", 6, 1)]
    assert_healthy(text, doc.model("B"), "B")


def test_every_line_broken_still_does_not_raise_and_reports_each() -> None:
    lines = [f"d(x{i}) = u +;" for i in range(50)]
    sections = "ACTION : u;\nCONFIG : " + ", ".join(f"x{i}" for i in range(50)) + ";"
    doc = analyze(model(body="\n".join(lines), sections=sections))
    assert [where(d) for d in doc.diagnostics] == [("DCML101", 4 + i, 11 + len(str(i))) for i in range(50)]
    assert len(doc.models[0].equation_for) == 50


# -- big inputs ---------------------------------------------------------------------------------


def test_a_document_of_several_megabytes() -> None:
    bart = seed_paths()[1].read_text(encoding="utf-8")
    parts = []
    for i in range(400):
        parts.append(bart.replace("BEGIN Bart", f"BEGIN Bart{i}"))
        if i % 40 == 7:
            parts.append(model(f"Broken{i}", body="d(x) = u +;"))
    parts.append("/* " + "filler comment " * 150_000 + "*/\n")  # 2.25 MB of comment
    parts.append("outside " * 50_000 + "\n")  # 400 kB of text outside any model
    text = "".join(parts)
    assert len(text) > 3_000_000
    started = time.perf_counter()
    doc = analyze(text)
    elapsed = time.perf_counter() - started
    assert len(doc.models) == 410
    assert codes(doc.diagnostics) == ["DCML101"] * 10 + ["DCML106"]
    last = doc.model("Bart399")
    assert not last.has_errors and len(last.configs) == 9
    begin = last.absolute(last.syntax.begin_span)
    assert (begin.line, begin.column, begin.offset) == (*position(text, find(text, "BEGIN Bart399")), begin.offset)
    assert elapsed < 30, f"{elapsed:.1f} s for {len(text) / 1e6:.1f} MB"


def test_a_line_of_100k_characters() -> None:
    n = 10_000
    names = ", ".join(f"param_{i}" for i in range(n))
    uses = " + ".join(f"param_{i}" for i in range(0, n, 50))  # 200 terms: within the nesting limit
    line = f"BEGIN Wide ACTION : u; PARAM : {names}; CONFIG : x; d(x) = u * ({uses}) + q; END;"
    assert len(line) > 100_000
    doc = analyze(line)
    assert_document_consistent(doc)
    undeclared = [d for d in doc.diagnostics if d.code == "DCML302"]
    assert [where(d) for d in undeclared] == [("DCML302", 1, line.index("+ q;") + 3)]
    unused = [d for d in doc.diagnostics if d.code == "DCML502"]
    assert len(unused) == n - n // 50
    assert where(unused[-1]) == ("DCML502", 1, line.index(f"param_{n - 1};") + 1)


def test_long_comment_and_long_name_lines() -> None:
    name = "v" * 100_000
    text = (
        "// " + "x" * 100_000 + "\n" + model(body=f"d(x) = {name} + u;", sections=f"ACTION : u, {name};\nCONFIG : x;")
    )
    doc = analyze(text)
    assert doc.diagnostics == ()
    assert doc.models[0].actions[1].name == name
    broken = analyze("BEGIN M " + "(" * 50_000 + "\nEND;\n")
    assert broken.errors
