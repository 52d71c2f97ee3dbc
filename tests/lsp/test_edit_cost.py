"""What an edit costs the server's event loop: a 10,000-line document's line map is derived from the
previous one (its line starts shifted), not rebuilt by scanning the whole text on every keystroke;
and the derived map is the one a fresh scan gives, whatever the edit and the line breaks."""

from __future__ import annotations

import pytest
from dcml.language import lines as core_lines
from dcml.lsp import positions
from dcml.lsp.documents import DocumentStore
from dcml.lsp.positions import LineMap
from hypothesis import given
from hypothesis import strategies as st
from lsprotocol import types

PIECES = st.lists(st.sampled_from(["a", "é", "😀", " ", "\n", "\r", "\r\n"]), max_size=8).map("".join)


@given(text=PIECES, new=PIECES, a=st.integers(0, 12), b=st.integers(0, 12))
def test_an_edited_line_map_is_the_one_a_scan_of_the_new_text_gives(text: str, new: str, a: int, b: int):
    start, end = sorted((min(a, len(text)), min(b, len(text))))
    edited_text = text[:start] + new + text[end:]
    edited = LineMap(text, "utf-16").edited(start, end, new, edited_text)
    fresh = LineMap(edited_text, "utf-16")
    assert edited.text == edited_text
    assert edited.starts == fresh.starts
    assert [edited.line_end(i) for i in range(edited.line_count)] == [
        fresh.line_end(i) for i in range(fresh.line_count)
    ]
    for offset in range(len(edited_text) + 1):
        assert edited.position(offset) == fresh.position(offset)


def test_an_edit_does_not_rescan_the_whole_document(monkeypatch: pytest.MonkeyPatch):
    text = "".join(f"BEGIN M{i}\nCONFIG : x;\nACTION : v;\nd(x) = v;\nEND;\n\n" for i in range(2000))
    doc = DocumentStore().open(types.TextDocumentItem(uri="file:///big.dcml", language_id="dcml", version=1, text=text))
    assert doc.lines.line_count == text.count("\n") + 1  # the first map: one scan

    def scanned(text: str) -> list[int]:
        raise AssertionError("the whole text was scanned for its lines after an edit")

    monkeypatch.setattr(core_lines, "line_starts", scanned)
    where = types.Range(types.Position(5001, 7), types.Position(5001, 7))  # in `d(x) = v;`
    doc.apply([types.TextDocumentContentChangePartial(range=where, text="1\n2")], 2)  # a line more
    edited = doc.snapshot().lines
    back = types.Range(types.Position(5001, 7), types.Position(5002, 1))
    doc.apply([types.TextDocumentContentChangePartial(range=back, text="")], 3)  # and it goes again
    monkeypatch.undo()
    assert edited.starts == positions.LineMap(edited.text).starts
    assert edited.position(edited.text.index("1\n2")) == types.Position(line=5001, character=7)
    assert doc.text == text
    assert doc.lines.starts == positions.LineMap(text).starts
