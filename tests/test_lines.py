"""The one line index (`dcml.language.lines`): lines end at `\\n`, `\\r\\n` or a lone `\\r`, as the
editor counts them, for the checker's positions, `dcml check`, the formatter and the services."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from dcml.language import analyze
from dcml.language.document import check_bytes, decode
from dcml.language.formatter import format_text
from dcml.language.lines import LineIndex, ending, normalise
from dcml.language.services.fixes import fixes
from dcml_test_helpers import clean_env

# One model, written with each kind of line break; `vv` (undeclared) is on line 4, column 8.
LINES = ["BEGIN R", "ACTION : v;", "CONFIG : x;", "d(x) = vv;", "END;", ""]
TEXTS = {
    "lf": "\n".join(LINES),
    "cr": "\r".join(LINES),
    "crlf": "\r\n".join(LINES),
    "mixed": "BEGIN R\nACTION : v;\r\nCONFIG : x;\rd(x) = vv;\nEND;\r",
}


def test_line_starts_and_positions():
    index = LineIndex("a\rb\r\nc\nd🚗e\r")
    assert index.starts == [0, 2, 5, 7, 11]
    assert index.line_count == 5
    assert [index.line_end(i) for i in range(5)] == [1, 3, 6, 10, 11]
    assert index.position(3)[:2] == (1, 1)  # the \r of \r\n ends line 1
    assert index.position(4)[:2] == (1, 2)  # between \r and \n: still line 1
    assert index.position(10)[:2] == (3, 3)  # columns in code points: 🚗 is one
    assert index.position(-5)[:2] == (0, 0) and index.position(99)[:2] == (4, 0)
    assert index.offset(3, 2) == 9 and index.offset(1, 50) == 3 and index.offset(9, 0) == 11
    assert index.span(2, 9)[:2] == (1, 0) and index.span(2, 9)[3:5] == (3, 2)


def test_normalise_keeps_every_offset():
    for text in TEXTS.values():
        normal = normalise(text)
        assert len(normal) == len(text)
        assert "\r" not in normal.replace("\r\n", "")
        assert LineIndex(normal).starts == LineIndex(text).starts
    same = "a\r\nb\n"
    assert normalise(same) is same  # nothing to change: no copy


@pytest.mark.parametrize("kind", sorted(TEXTS))
def test_diagnostic_positions_follow_the_editors_lines(kind: str):
    text = TEXTS[kind]
    where = {(d.code, d.span.line, d.span.column) for d in analyze(text).diagnostics}
    assert where == {("DCML302", 3, 7), ("DCML501", 1, 9)}
    assert {(d.code, d.span.line, d.span.column) for d in check_bytes(text.encode())} == where


@pytest.mark.parametrize("kind", sorted(TEXTS))
def test_dcml_check_prints_the_editors_line_and_column(kind: str, tmp_path: Path):
    path = tmp_path / f"{kind}.dcml"
    path.write_bytes(TEXTS[kind].encode())
    done = subprocess.run(
        [sys.executable, "-m", "dcml.cli.check", path.name],
        cwd=tmp_path,
        capture_output=True,
        env=clean_env(),
        timeout=60,
        check=False,
    )
    assert done.stdout.decode().splitlines()[:2] == [
        f"{path.name}:2:10: warning DCML501 action `v` is declared but never used",
        f"{path.name}:4:8: error DCML302 `vv` is not declared; did you mean `v`?",
    ]


def test_a_line_comment_ends_at_a_lone_cr():
    text = "// a note\rBEGIN R\rACTION : v; // used below\rCONFIG : x;\rd(x) = v;\rEND;\r"
    document = analyze(text)
    assert [m.name for m in document.models] == ["R"]
    assert document.diagnostics == ()


def test_an_invalid_byte_is_placed_on_the_editors_line():
    text, (problem,) = decode(b"BEGIN R\rACTION : v;\r\n\xff")
    assert text[problem.span.offset] == "\ufffd"
    assert (problem.span.line, problem.span.column) == (2, 0)


def test_the_formatter_keeps_lone_cr_line_endings():
    ugly = "BEGIN R\rACTION :   v;\r// note\rCONFIG : x;\rd(x)=v;\rEND;"
    assert format_text(ugly) == "BEGIN R\rACTION : v;\r// note\rCONFIG : x;\rd(x) = v;\rEND;\r"
    assert ending("a\rb\r") == "\r" and ending("a\r\nb\r\n") == "\r\n" and ending("a\rb\n") == "\n"


def test_a_fix_finds_the_lines_of_a_cr_text():
    # Removing the unused action `w` takes its own line away, as in a text with `\n`s.
    text = "BEGIN R\rACTION : v,\r    w;\rCONFIG : x;\rd(x) = v;\rEND;\r"
    document = analyze(text)
    (unused,) = [d for d in document.diagnostics if d.code == "DCML501"]
    (fix,) = [f for f in fixes(document, unused.span.offset, unused.span.offset) if "Remove" in f.title]
    fixed = text
    for edit in sorted(fix.edits, key=lambda e: e.start, reverse=True):
        fixed = fixed[: edit.start] + edit.text + fixed[edit.end :]
    assert analyze(fixed).diagnostics == ()
    assert normalise(fixed) == "BEGIN R\nACTION : v;\nCONFIG : x;\nd(x) = v;\nEND;\n"


# A quick fix writes the document's own line break (issue 21): each case is (lines before, the
# fix's title, lines after), joined with `\n`, `\r` or `\r\n`.
FIX_CASES = {
    "remove": (["BEGIN R", "ACTION : v,", "    w;", "CONFIG : x;", "d(x) = v;", "END;", ""], "Remove unused",
               ["BEGIN R", "ACTION : v;", "CONFIG : x;", "d(x) = v;", "END;", ""]),
    "declare": (["BEGIN R", "ACTION : v;", "CONFIG : x;", "d(x) = v * r;", "END;", ""], "Declare `r` as parameter",
                ["BEGIN R", "ACTION : v;", "PARAM : r;", "CONFIG : x;", "d(x) = v * r;", "END;", ""]),
    "equation": (["BEGIN R", "ACTION : v;", "CONFIG : x, y;", "d(x) = v;", "END;", ""], "Add a differential",
                 ["BEGIN R", "ACTION : v;", "CONFIG : x, y;", "d(x) = v;", "d(y) = 0;", "END;", ""]),
    "reorder": (["BEGIN R", "// the state", "CONFIG : x;", "d(x) = v;", "ACTION : v;", "END;", ""], "Reorder",
                ["BEGIN R", "ACTION : v;", "// the state", "CONFIG : x;", "d(x) = v;", "END;", ""]),
    "end": (["BEGIN R", "ACTION : v;", "CONFIG : x;", "d(x) = v;"], "Insert `END;`",
            ["BEGIN R", "ACTION : v;", "CONFIG : x;", "d(x) = v;", "END;"]),
}  # fmt: skip


def applied(text: str, title: str) -> str:
    document = analyze(text)
    (fix,) = [f for f in fixes(document, 0, len(text)) if f.title.startswith(title)]
    for edit in sorted(fix.edits, key=lambda e: e.start, reverse=True):
        text = text[: edit.start] + edit.text + text[edit.end :]
    return text


@pytest.mark.parametrize("eol", ["\n", "\r", "\r\n"], ids=["lf", "cr", "crlf"])
@pytest.mark.parametrize("case", sorted(FIX_CASES))
def test_a_fix_writes_the_documents_own_line_break(case: str, eol: str):
    before, title, after = FIX_CASES[case]
    fixed = applied(eol.join(before), title)
    assert fixed == eol.join(after)
    assert analyze(fixed).diagnostics == ()


def test_a_fix_in_a_mixed_text_writes_lf():
    text = "BEGIN R\r\nACTION : v;\nCONFIG : x, y;\r\nd(x) = v;\r\nEND;\r\n"
    assert (
        applied(text, "Add a differential")
        == "BEGIN R\r\nACTION : v;\nCONFIG : x, y;\r\nd(x) = v;\nd(y) = 0;\r\nEND;\r\n"
    )
