"""`dcml check` and the server place a diagnostic on the same line and column (the one line index of
the core), whatever the line breaks (`\\n`, `\\r\\n`, a lone `\\r`, mixed) and with characters
outside the BMP before it: the server's column, in the client's encoding, names the same character."""

from __future__ import annotations

import bisect
import re
import subprocess
import sys
from pathlib import Path

import pytest
from dcml_test_helpers import clean_env

from .conftest import line_starts, offset_of, open_doc

pytestmark = pytest.mark.asyncio(loop_scope="session")

LINES = ["/** 🚗 a note */ BEGIN R", "ACTION : v; // 😀 unused", "CONFIG : x;", "/* 𝛑 */ d(x) = vv;", "END;", ""]
TEXTS = {
    "cr": "\r".join(LINES),
    "crlf": "\r\n".join(LINES),
    "mixed": "\n".join(LINES[:2]) + "\r\n" + "\r".join(LINES[2:]),
    "lf": "\n".join(LINES),
}
# path:line:col: severity CODE message, 1-based, columns in code points
_LINE = re.compile(r"^[^:]+:(\d+):(\d+): \w+ (DCML\d{3}) ")


def checked(text: str, folder: Path) -> list[tuple[str, int, int]]:
    """`dcml check`'s (code, line, column) of each diagnostic of `text`, 0-based."""
    path = folder / "model.dcml"
    path.write_bytes(text.encode("utf-8"))
    done = subprocess.run(
        [sys.executable, "-m", "dcml.cli.main", "check", path.name],
        cwd=folder,
        capture_output=True,
        env=clean_env(),
        timeout=60,
        check=False,
    )
    found = [_LINE.match(line) for line in done.stdout.decode("utf-8").splitlines()]
    return sorted((m[3], int(m[1]) - 1, int(m[2]) - 1) for m in found if m)


@pytest.mark.parametrize("kind", sorted(TEXTS))
async def test_check_and_server_agree_on_line_and_column(client, kind: str, tmp_path: Path):
    text = TEXTS[kind]
    expected = [("DCML302", 3, 15), ("DCML501", 1, 9)]  # `vv` after `/* 𝛑 */ d(x) = `; the action `v`
    assert checked(text, tmp_path) == expected
    doc = open_doc(client, text, f"breaks-{kind}")
    starts = line_starts(text)
    served = []
    for d in await doc.diagnostics():
        offset = offset_of(text, d.range.start, client.encoding)  # the character the client's column names
        assert d.range.start.line == bisect.bisect_right(starts, offset) - 1
        served.append((str(d.code), d.range.start.line, offset - starts[d.range.start.line]))
    assert sorted(served) == expected
    doc.close()
