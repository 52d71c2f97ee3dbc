"""The first mistakes a newcomer makes get one error each, with a hint that names the fix; and no
message ever carries a control character from the file to the user's terminal."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from dcml.language import analyze
from dcml.language.quoting import escape, quote
from dcml_test_helpers import clean_env, codes, model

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
