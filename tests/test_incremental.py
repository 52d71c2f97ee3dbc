"""Incremental analysis: `Analyzer` reuses every model whose text did not change, and the result is
exactly what a fresh analysis of the new text gives (diagnostics, absolute positions, equations)."""

from __future__ import annotations

from dcml.language import Analyzer, analyze
from dcml_test_helpers import assert_document_consistent, corpus, find, snapshot
from hypothesis import given, settings
from hypothesis import strategies as st


def robot(name: str, extra: str = "") -> str:
    return (
        f"/** {name}: a unicycle */\n"
        f"BEGIN {name}\n"
        "ACTION : v, w;\n"
        "PARAM : /** wheel radius */ r;\n"
        "CONFIG : x, y, theta;\n"
        "VAR : s;\n"
        "s = r * v;\n"
        "d(x) = s * cos(theta);\n"
        "d(y) = s * sin(theta);\n"
        f"d(theta) = w{extra};\n"
        "END;\n"
    )


CORPUS = corpus()
NAMES = ["Alpha", "Bravo", "Charlie", "Delta", "Echo"]
DOCUMENT = "// five robots\n\n" + "\n".join(robot(n) for n in NAMES)


def reanalyse(before: str, after: str) -> tuple[Analyzer, object]:
    analyzer = Analyzer()
    first = analyzer.analyze(before)
    assert snapshot(first) == snapshot(analyze(before))
    return analyzer, analyzer.analyze(after)


def assert_same_as_fresh(doc) -> None:
    fresh = analyze(doc.text)
    assert snapshot(doc) == snapshot(fresh)
    assert doc.diagnostics == fresh.diagnostics
    assert_document_consistent(doc)


def edit_model(text: str, name: str, old: str, new: str) -> str:
    start = find(text, f"BEGIN {name}\n")
    at = find(text, old, start=start)
    assert at <= find(text, "END;", start=start)
    return text[:at] + new + text[at + len(old) :]


def test_unchanged_document_reuses_every_model() -> None:
    analyzer = Analyzer()
    first = analyzer.analyze(DOCUMENT)
    assert analyzer.reused == 0
    second = analyzer.analyze(DOCUMENT)
    assert analyzer.reused == len(NAMES)
    assert snapshot(second) == snapshot(first)


def test_edit_inside_one_model() -> None:
    after = edit_model(DOCUMENT, "Charlie", "d(theta) = w;", "d(theta) = w / r;")
    analyzer, doc = reanalyse(DOCUMENT, after)
    assert analyzer.reused == len(NAMES) - 1
    assert doc.diagnostics == ()
    assert_same_as_fresh(doc)
    eq = doc.model("Charlie").equation_for["theta"]
    span = doc.model("Charlie").absolute(eq.span)
    assert doc.text[span.offset : span.end_offset] == "d(theta) = w / r;"


def test_edit_that_adds_lines_above_other_models() -> None:
    after = edit_model(DOCUMENT, "Alpha", "VAR : s;\n", "VAR : s, k;\n\n\n// three more lines\nk = 2 * s;\n")
    analyzer, doc = reanalyse(DOCUMENT, after)
    assert analyzer.reused == len(NAMES) - 1
    assert_same_as_fresh(doc)
    assert [d.code for d in doc.diagnostics] == ["DCML504"]  # k is never used
    for name in NAMES[1:]:  # every later model moved down by four lines, and knows it
        m = doc.model(name)
        begin = m.absolute(m.syntax.begin_span)
        assert begin.offset == find(after, f"BEGIN {name}\n")
        assert begin.line == after.count("\n", 0, begin.offset)
        assert m.doc == f"{name}: a unicycle"
        hit = doc.occurrence_at(find(after, "cos(theta)", start=begin.offset) + 4)
        assert hit is not None and hit[0] is m and hit[1].name == "theta"


def test_edit_that_removes_lines_above_other_models() -> None:
    after = edit_model(DOCUMENT, "Bravo", "VAR : s;\ns = r * v;\n", "")
    after = edit_model(after, "Bravo", "d(x) = s *", "d(x) = r * v *")
    after = edit_model(after, "Bravo", "d(y) = s *", "d(y) = r * v *")
    analyzer, doc = reanalyse(DOCUMENT, after)
    assert analyzer.reused == len(NAMES) - 1
    assert doc.diagnostics == ()
    assert_same_as_fresh(doc)


def test_edit_that_renames_a_model_to_a_duplicate() -> None:
    after = edit_model(DOCUMENT, "Delta", "BEGIN Delta", "BEGIN Bravo")
    analyzer, doc = reanalyse(DOCUMENT, after)
    assert analyzer.reused == len(NAMES) - 1
    assert_same_as_fresh(doc)
    (d,) = doc.diagnostics
    assert d.code == "DCML201"
    assert d.span.offset == find(after, "Bravo", 2)  # the second `BEGIN Bravo` (the first is in a doc comment)
    assert f"line {after.count(chr(10), 0, find(after, 'BEGIN Bravo')) + 1}" in d.message
    # and back: the duplicate disappears, every model reused but the renamed one
    doc = analyzer.analyze(DOCUMENT)
    assert analyzer.reused == len(NAMES) - 1 and doc.diagnostics == ()
    assert_same_as_fresh(doc)


def test_edit_that_breaks_a_model_in_half() -> None:
    after = edit_model(DOCUMENT, "Charlie", "VAR : s;\n", "VAR : s;\nEND;\nBEGIN CharlieTail\n")
    analyzer, doc = reanalyse(DOCUMENT, after)
    assert analyzer.reused == len(NAMES) - 1
    assert_same_as_fresh(doc)
    assert [m.name for m in doc.models] == ["Alpha", "Bravo", "Charlie", "CharlieTail", "Delta", "Echo"]
    assert doc.has_errors
    head, tail = doc.model("Charlie"), doc.model("CharlieTail")
    assert head.equations == () and [e.label for e in tail.equations] == ["s", "d(x)", "d(y)", "d(theta)"]


def test_edit_that_removes_an_end_merges_two_models() -> None:
    after = edit_model(DOCUMENT, "Bravo", "END;\n", "\n")
    analyzer, doc = reanalyse(DOCUMENT, after)
    assert analyzer.reused == len(NAMES) - 1  # Charlie still starts its own chunk at its BEGIN
    assert_same_as_fresh(doc)
    assert [d.code for d in doc.diagnostics] == ["DCML103"]
    assert doc.model("Charlie").doc == "Charlie: a unicycle"


def test_edit_that_breaks_a_model_keeps_the_others_clean() -> None:
    after = edit_model(DOCUMENT, "Echo", "d(x) = s * cos(theta);", "d(x) = s * cos(theta")
    analyzer, doc = reanalyse(DOCUMENT, after)
    assert analyzer.reused == len(NAMES) - 1
    assert_same_as_fresh(doc)
    echo = doc.model("Echo")
    span = echo.absolute(echo.span)
    assert doc.errors and all(span.offset <= d.span.offset <= span.end_offset for d in doc.diagnostics)


def test_a_sequence_of_keystrokes() -> None:
    """Type a new equation into one model character by character: every step equals a fresh analysis."""
    analyzer = Analyzer()
    analyzer.analyze(DOCUMENT)
    insert_at = find(DOCUMENT, "END;", start=find(DOCUMENT, "BEGIN Delta"))
    typed = "d(q) = sin(theta) / (2 * r);\n"
    for i in range(1, len(typed) + 1):
        text = DOCUMENT[:insert_at] + typed[:i] + DOCUMENT[insert_at:]
        doc = analyzer.analyze(text)
        assert analyzer.reused == len(NAMES) - 1, typed[:i]
        assert_same_as_fresh(doc)


def test_edit_of_text_between_models_reuses_them_all() -> None:
    after = DOCUMENT.replace("// five robots\n", "// five robots\n// and a second comment line\n\n")
    analyzer, doc = reanalyse(DOCUMENT, after)
    assert analyzer.reused == len(NAMES)
    assert_same_as_fresh(doc)


# Example counts halved (150, 120) to keep `make test` short; failures found are kept in .hypothesis/.
@settings(max_examples=75, deadline=None)
@given(
    st.sampled_from(sorted(CORPUS)),
    st.sampled_from(sorted(CORPUS)),
    st.integers(min_value=0),
    st.integers(min_value=0, max_value=30),
    st.text(max_size=20),
)
def test_any_edit_gives_what_a_fresh_analysis_gives(first: str, second: str, at: int, cut: int, insert: str) -> None:
    before = CORPUS[first] + "\n" + CORPUS[second].replace("BEGIN ", "BEGIN Second")
    at %= len(before) + 1
    after = before[:at] + insert + before[at + cut :]
    analyzer = Analyzer()
    analyzer.analyze(before)
    doc = analyzer.analyze(after)
    assert_same_as_fresh(doc)
    doc = analyzer.analyze(before)  # and undo
    assert_same_as_fresh(doc)


# Fragments that move model boundaries: an edit made of them is what the incremental splitter
# (`resplit`) must get right — a model closed or opened, a comment opened or closed, a keyword typed.
_BOUNDARY_PIECES = ["END;", "BEGIN X ", "/*", "*/", "/** doc */", ";", "END", "x", " ", "\n", "BEGIN", "//", ",", ":"]


@settings(max_examples=60, deadline=None)
@given(
    edits=st.lists(
        st.tuples(
            st.floats(0, 1),
            st.integers(0, 20),
            st.lists(st.sampled_from(_BOUNDARY_PIECES), max_size=3),
        ),
        min_size=1,
        max_size=12,
    )
)
def test_a_sequence_of_boundary_edits_gives_what_a_fresh_analysis_gives(edits) -> None:
    """One Analyzer through a sequence of edits, compared with a fresh analysis after each."""
    text = "\n".join(list(CORPUS.values())[:4])
    analyzer = Analyzer()
    analyzer.analyze(text)
    for where, length, pieces in edits:
        at = int(where * len(text))
        text = text[:at] + "".join(pieces) + text[at + length :]
        assert snapshot(analyzer.analyze(text)) == snapshot(analyze(text))
