"""The first mistakes a newcomer makes get one error each, with a hint that names the fix; and no
message ever carries a control character from the file to the user's terminal."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from dcml.language import analyze
from dcml.language.quoting import escape, quote
from dcml_test_helpers import assert_document_consistent, clean_env, codes, model, where

# -- terminal safety ------------------------------------------------------------------------

#: A window title, a screen clear, a colour, a bell, a right-to-left override, a C1 control.
NASTY = "\x1b]0;owned\x07\x1b[2J\x1b[31m\u202e\x9b\x00"


def is_terminal_safe(text: str) -> bool:
    return all(c.isprintable() or c == "\n" for c in text)


def test_escape_makes_every_character_printable() -> None:
    every = "".join(map(chr, range(0x2FF))) + "\u200e\u202e\u2066\u2028\ufeff"
    escaped = escape(every)
    assert escaped.isprintable()
    assert escape("plain `text` → π") == "plain `text` → π"
    assert escape("\x1b[2J\n\t\u202e") == "\\x1b[2J\\n\\t\\u202e"
    assert quote("a" * 40, 30) == "`" + "a" * 30 + "…`"
    assert quote("one\ntwo") == "`one…`"


@pytest.mark.parametrize(
    ("text", "code"),
    [
        (NASTY + "\n" + model(), "DCML106"),
        (model() + "junk " + NASTY + "\n", "DCML106"),
        (model(body=f"d(x) = u {NASTY};"), "DCML105"),
        (model(body="d(x) = u \x1b;"), "DCML105"),
        (model(sections=f"ACTION : u;\nCONFIG : x{NASTY};"), "DCML105"),
    ],
    ids=["before-a-model", "after-a-model", "in-an-equation", "escape-alone", "in-a-list"],
)
def test_messages_never_carry_control_characters(text: str, code: str) -> None:
    found = analyze(text).diagnostics
    assert code in codes(found)
    for d in found:
        assert is_terminal_safe(d.message), repr(d.message)
    assert any("\\x1b" in d.message for d in found if d.code == code)


def test_dcml_check_prints_no_control_characters(tmp_path: Path) -> None:
    """The whole path from file to terminal: text outside a model, a stray escape sequence, and a
    file whose name holds an escape sequence."""
    name = "ok\x1b[2J.dcml"
    (tmp_path / name).write_text(NASTY + "\n" + model(body="d(x) = u \x1b]0;t\x07;"), encoding="utf-8")
    proc = subprocess.run(
        [sys.executable, "-m", "dcml.cli.check", "--color", "never", str(tmp_path / name)],
        capture_output=True,
        text=True,
        env=clean_env(),
        timeout=60,
    )
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "DCML106" in proc.stdout and "DCML105" in proc.stdout
    assert is_terminal_safe(proc.stdout + proc.stderr), repr(proc.stdout + proc.stderr)
    assert "ok\\x1b[2J.dcml:" in proc.stdout


# -- first errors -----------------------------------------------------------------------------


def M(sections: str = "ACTION : u;\nCONFIG : x;", body: str = "d(x) = u;") -> str:
    return model(sections=sections, body=body)


#: (id, text, code, line, column, fragments of the message): each is the document's only diagnostic.
FIRST_ERRORS = [
    (
        "PARAMS",
        M("ACTION : u;\nPARAMS : L;\nCONFIG : x;", "d(x) = u * L;"),
        "DCML101",
        3,
        1,
        ["`PARAMS` is not a section keyword", "did you mean `PARAM`?"],
    ),
    (
        "Config",
        M("ACTION : u;\nConfig : x;"),
        "DCML101",
        3,
        1,
        ["keywords are upper case", "`CONFIG`"],
    ),
    (
        "begin",
        "begin Car\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n",
        "DCML106",
        1,
        1,
        ["keywords are upper case", "`BEGIN Car`"],
    ),
    ("end", "BEGIN Car\nACTION : u;\nCONFIG : x;\nd(x) = u;\nend;\n", "DCML101", 5, 1, ["upper case", "`END;`"]),
    (
        "star-star",
        M("ACTION : u;\nCONFIG : x, theta;", "d(x) = u * cos(theta) ** 2;\nd(theta) = u;"),
        "DCML101",
        4,
        23,
        ["`**`", "`^`", "cos(theta) ^ 2"],
    ),
    ("hash-comment", M(body="# comment\nd(x) = u;"), "DCML105", 4, 1, ["`#`", "`//`"]),
    ("hash-after", M(body="d(x) = u;  # the speed"), "DCML105", 4, 12, ["`#`", "`//`"]),
    ("hash-on-top", "# my robot\n" + M(), "DCML106", 1, 1, ["`# my robot`", "`//`"]),
    (
        "theta",
        M("ACTION : u;\nCONFIG : x, θ;", "d(x) = u * cos(θ);\nd(θ) = u;"),
        "DCML110",
        3,
        13,
        ["`θ`", "ASCII", "`theta`"],
    ),
    (
        "accented",
        M("ACTION : vitesse_é;\nCONFIG : x;", "d(x) = vitesse_é;"),
        "DCML110",
        2,
        10,
        ["`vitesse_é`", "`vitesse_e`"],
    ),
    (
        "BEGIN-alone",
        "BEGIN\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n",
        "DCML101",
        1,
        1,
        ["model's name", "`BEGIN Name`"],
    ),
    (
        "list-ends-with-comma",
        M("ACTION : u;\nPARAM : L,;\nCONFIG : x;", "d(x) = u * L;"),
        "DCML101",
        3,
        10,
        ["ends with a name", "remove the `,`"],
    ),
    (
        "ACTION-equals",
        M("ACTION = v, w;\nCONFIG : x;", "d(x) = v * w;"),
        "DCML101",
        2,
        8,
        ["`:`", "`ACTION : v, w;`"],
    ),
]


@pytest.mark.parametrize(
    ("text", "code", "line", "column", "fragments"), [c[1:] for c in FIRST_ERRORS], ids=[c[0] for c in FIRST_ERRORS]
)
def test_first_errors_get_one_error_with_a_hint(text: str, code: str, line: int, column: int, fragments) -> None:
    doc = analyze(text)
    assert_document_consistent(doc)
    found = [(*where(d), d.message) for d in doc.diagnostics]
    assert len(found) == 1, found
    assert found[0][:3] == (code, line, column), found
    for fragment in fragments:
        assert fragment in found[0][3], found


def test_a_misspelt_section_still_declares_its_names() -> None:
    (m,) = analyze(M("ACTION : u;\nPARAMS : L, r;\nCONFIG : x;", "d(x) = u * L * r;")).models
    assert [(d.name, d.kind.value) for d in m.declarations] == [
        ("u", "ACTION"),
        ("L", "PARAM"),
        ("r", "PARAM"),
        ("x", "CONFIG"),
    ]


def test_a_non_ascii_name_is_one_error_per_name_and_keeps_the_model() -> None:
    doc = analyze(M("ACTION : u, ω;\nCONFIG : x, θ;", "d(x) = u * cos(θ);\nd(θ) = ω * sin(θ);"))
    assert [where(d) for d in doc.diagnostics] == [("DCML110", 2, 13), ("DCML110", 3, 13)]
    assert [d.data.get("suggestion") for d in doc.diagnostics] == ["omega", "theta"]
    (m,) = doc.models
    assert [e.label for e in m.equations] == ["d(x)", "d(θ)"] and all(e.expr is not None for e in m.equations)


def test_power_written_with_two_stars_keeps_the_equation() -> None:
    (m,) = analyze(M(body="d(x) = u ** 2;")).models
    assert m.equation_for["x"].expr is not None


def test_a_hash_that_is_not_a_comment_is_a_stray_character() -> None:
    (d,) = analyze(M(body="d(x) = u #;")).diagnostics
    assert where(d) == ("DCML105", 4, 10) and "stray character `#`" in d.message
