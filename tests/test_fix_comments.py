"""The quick fix "Remove unused …" (DCML501–504) keeps every comment that is not the removed
name's own: its doc comment goes, and so does a comment after it on its line when the name stands
alone on that line; everything else stays where it was, verbatim."""

from __future__ import annotations

import itertools
import re

import pytest
from dcml.language import analyze
from dcml.language.services.editor_lexer import T, tokens
from dcml.language.services.fixes import Fix, fixes_for
from hypothesis import given, settings
from hypothesis import strategies as st

UNUSED = ("DCML501", "DCML502", "DCML503", "DCML504")


def remove_fix(text: str, name: str) -> Fix:
    document = analyze(text)
    diag = next(d for d in document.diagnostics if d.code in UNUSED and d.data.get("name") == name)
    (fix,) = [f for f in fixes_for(document, diag) if f.title.startswith("Remove unused")]
    return fix


def apply(text: str, fix: Fix) -> str:
    edits = sorted(fix.edits, key=lambda e: e.start)
    assert all(a.end <= b.start for a, b in itertools.pairwise(edits)), "edits overlap"
    for edit in reversed(edits):
        text = text[: edit.start] + edit.text + text[edit.end :]
    return text


def comments(text: str) -> list[str]:
    return [t.text for t in tokens(text) if t.type is T.COMMENT]


def removed(text: str, name: str) -> str:
    fixed = apply(text, remove_fix(text, name))
    diagnostics = analyze(fixed).diagnostics
    assert not [d for d in diagnostics if d.is_error], (fixed, diagnostics)
    assert not [d for d in diagnostics if d.code in UNUSED and d.data.get("name") == name], fixed
    return fixed


def doc(sections: str, equations: str = "d(x) = v;") -> str:
    return f"BEGIN M\n{sections}\nCONFIG : x;\n{equations}\nEND;\n"


# (sections, equation, name removed, sections expected); CONFIG and the equation are kept as they are.
CASES = [
    pytest.param(
        "ACTION : v,  // forward speed\n         w;",
        "d(x) = v;",
        "w",
        "ACTION : v;  // forward speed",
        id="last-name-keeps-the-previous-names-comment",
    ),
    pytest.param(
        "ACTION : v,  // forward speed\n         w;  // turn rate",
        "d(x) = w;",
        "v",
        "ACTION :\n         w;  // turn rate",
        id="first-name-takes-its-own-trailing-comment",
    ),
    pytest.param(
        "ACTION : v, // speed\n         w, // spare\n         u; // turn",
        "d(x) = v * u;",
        "w",
        "ACTION : v, // speed\n         u; // turn",
        id="middle-one-per-line",
    ),
    pytest.param(
        "ACTION : v, // speed\n         w, // spare\n         u; // turn",
        "d(x) = v * w;",
        "u",
        "ACTION : v, // speed\n         w; // spare",
        id="last-one-per-line",
    ),
    pytest.param(
        "ACTION : /** speed */ v, /** spare */ w;",
        "d(x) = v;",
        "w",
        "ACTION : /** speed */ v;",
        id="doc-comments-on-one-line-last",
    ),
    pytest.param(
        "ACTION : /** speed */ v, /** spare */ w;",
        "d(x) = w;",
        "v",
        "ACTION : /** spare */ w;",
        id="doc-comments-on-one-line-first",
    ),
    pytest.param(
        "ACTION :\n  /** speed */\n  v,\n  /** spare */\n  w,\n  /** turn */\n  u;",
        "d(x) = v * u;",
        "w",
        "ACTION :\n  /** speed */\n  v,\n  /** turn */\n  u;",
        id="doc-comments-above-middle",
    ),
    pytest.param(
        "ACTION :\n  /** speed */\n  v,\n  /** spare */\n  w,\n  /** turn */\n  u;",
        "d(x) = v * w;",
        "u",
        "ACTION :\n  /** speed */\n  v,\n  /** spare */\n  w;",
        id="doc-comments-above-last",
    ),
    pytest.param(
        "ACTION :\n  /** speed */\n  v,\n  /** spare */\n  w;",
        "d(x) = w;",
        "v",
        "ACTION :\n  /** spare */\n  w;",
        id="doc-comments-above-first",
    ),
    pytest.param(
        "ACTION : v, w, u; // the inputs",
        "d(x) = v * u;",
        "w",
        "ACTION : v, u; // the inputs",
        id="a-comment-of-the-whole-line-stays-middle",
    ),
    pytest.param(
        "ACTION : v, w, u; // the inputs",
        "d(x) = v * w;",
        "u",
        "ACTION : v, w; // the inputs",
        id="a-comment-of-the-whole-line-stays-last",
    ),
    pytest.param(
        "ACTION : v /* m/s */, w;",
        "d(x) = v;",
        "w",
        "ACTION : v /* m/s */;",
        id="block-comment-of-the-kept-name",
    ),
    pytest.param(
        "ACTION : v, /* between */ w, u;",
        "d(x) = v * u;",
        "w",
        "ACTION : v, /* between */ u;",
        id="a-plain-block-comment-before-the-name-is-kept",
    ),
    pytest.param(
        "ACTION :\n  v,\n  // spare input, for later\n  w;",
        "d(x) = v;",
        "w",
        "ACTION :\n  v;\n  // spare input, for later",
        id="a-line-comment-above-is-kept",
    ),
    pytest.param(
        "ACTION : v, /** doc of w */\n  w;",
        "d(x) = w;",
        "v",
        "ACTION : /** doc of w */\n  w;",
        id="the-next-names-doc-on-the-removed-names-line-stays",
    ),
    pytest.param(
        "ACTION : v;\nCONST : a = 1, // one\n  g = -9.81; // gravity",
        "d(x) = v * a;",
        "g",
        "ACTION : v;\nCONST : a = 1; // one",
        id="constants-with-values",
    ),
    pytest.param(
        "ACTION : v;\nPARAM : p; // mass",
        "d(x) = v;",
        "p",
        "ACTION : v;",
        id="single-name-section-with-its-comment",
    ),
    pytest.param(
        "ACTION : v;\nPARAM : /** mass */ p;",
        "d(x) = v;",
        "p",
        "ACTION : v;",
        id="single-name-section-with-its-doc",
    ),
    pytest.param(
        "ACTION : v; PARAM : p; // inputs and mass",
        "d(x) = v;",
        "p",
        "ACTION : v; // inputs and mass",
        id="single-name-section-sharing-its-line",
    ),
    pytest.param(
        "ACTION : v,w,u;",
        "d(x) = v * u;",
        "w",
        "ACTION : v,u;",
        id="no-spaces",
    ),
]


@pytest.mark.parametrize(("sections", "equation", "name", "expected"), CASES)
def test_remove_unused_keeps_the_other_comments(sections: str, equation: str, name: str, expected: str) -> None:
    text = doc(sections, equation)
    assert removed(text, name) == doc(expected, equation)


def test_a_variable_goes_with_its_equation_and_their_comments() -> None:
    text = doc("ACTION : v;\nVAR : t; // temporary", "d(x) = v; // motion\nt = 2; // two\n// the end")
    fixed = removed(text, "t")
    assert fixed == doc("ACTION : v;", "d(x) = v; // motion\n// the end")


def test_blank_lines_around_the_removed_name() -> None:
    text = doc("ACTION :\n  v,\n  w,\n\n  u;", "d(x) = v * u;")
    assert removed(text, "w") == doc("ACTION :\n  v,\n\n  u;", "d(x) = v * u;")
    text = doc("ACTION :\n  v,\n\n  w,\n\n  u;", "d(x) = v * u;")
    assert removed(text, "w") == doc("ACTION :\n  v,\n\n  u;", "d(x) = v * u;")


def test_crlf_line_endings() -> None:
    text = "BEGIN M\r\nACTION : v, // speed\r\n  w; // spare\r\nCONFIG : x;\r\nd(x) = v;\r\nEND;\r\n"
    assert removed(text, "w") == "BEGIN M\r\nACTION : v; // speed\r\nCONFIG : x;\r\nd(x) = v;\r\nEND;\r\n"


# -- many layouts --------------------------------------------------------------------------------

NAMES = ["v", "w", "u", "s"]


@st.composite
def sections(draw: st.DrawFn) -> tuple[str, str, str, list[str]]:
    """An ACTION or CONST list of 2–4 names, on one line or one per line (blank lines between some),
    with doc comments, trailing comments and a comment after the list: the text, the used names'
    product, the name to remove and the comments that must remain, in order."""
    n = draw(st.integers(2, 4))
    names = NAMES[:n]
    gone = draw(st.sampled_from(names))
    column = draw(st.booleans())
    constants = draw(st.booleans())
    space = draw(st.sampled_from([" ", "  ", ""]))
    body = ("CONST :" if constants else "ACTION :") + ("" if column else " ")
    keep = []
    for i, name in enumerate(names):
        doc_comment = draw(st.sampled_from([None, f"/** doc {name} */"]))
        kinds = [None, f"/* note {name} */"] + ([f"// note {name}"] if column else [])
        note = draw(st.sampled_from(kinds))  # a line comment would end a one-line list
        before = note is not None and note.startswith("/*") and draw(st.booleans())
        above = column and doc_comment is not None and draw(st.booleans())
        if column:
            body += "\n" * draw(st.integers(1, 2)) + "  "
        if doc_comment:
            body += f"{doc_comment}\n  " if above else f"{doc_comment} "
        body += name + (f" = {i + 1}" if constants else "")
        body += (f" {note}" if before else "") + (";" if i == n - 1 else ",")
        if note and not before:
            body += f" {note}"
        if not column and i < n - 1:
            body += space or (" " if note and not before else "")
        if doc_comment and name != gone:
            keep.append(doc_comment)
        if note and (name != gone or not column):  # alone on its line, the note goes with the name
            keep.append(note)
    if not column and draw(st.booleans()):
        body += " // the whole list"  # shared by every name: always kept
        keep.append("// the whole list")
    order = [c for c in comments(body) if c in keep]
    used = " * ".join(n for n in names if n != gone)
    if constants:
        body = "ACTION : a;\n" + body
        used = f"a * {used}"
    return body, used, gone, order


def trailing_blanks(text: str) -> int:
    return sum(line != line.rstrip() for line in text.splitlines())


@settings(max_examples=400, deadline=None)
@given(sections())
def test_random_layouts_keep_every_comment_of_a_kept_name(case: tuple[str, str, str, list[str]]) -> None:
    body, product, gone, kept = case
    text = doc(body, f"d(x) = {product}; // equation")
    fixed = removed(text, gone)
    assert analyze(fixed).diagnostics == (), fixed
    assert comments(fixed) == [*kept, "// equation"], fixed
    assert trailing_blanks(fixed) <= trailing_blanks(text), fixed
    assert blank_run(fixed) <= blank_run(text), fixed  # no run of blank lines made longer


def blank_run(text: str) -> int:
    """The most blank lines in a row."""
    return max((len(run) for run in re.findall(r"\n(?:[ \t]*\n)+", text)), default=0)
