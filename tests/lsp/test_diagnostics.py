"""Diagnostics: pushed on open, change (debounced, latest version wins) and save; pulled where the
client supports it; correct on broken documents."""

from __future__ import annotations

import asyncio

import pytest
from lsprotocol import types

from .conftest import BART, codes, open_doc, published

pytestmark = pytest.mark.asyncio(loop_scope="session")

BROKEN = """BEGIN Broken
ACTION : v, omega, unused_a;
CONFIG : x, y, theta;
d(x) = v * cos(thetaa);
d(y) = v * sin(theta)
d(theta) = omega;
END;
"""


async def test_broken_document(client):
    doc = open_doc(client, BROKEN, "broken")
    items = await doc.diagnostics()
    assert codes(items) == ["DCML104", "DCML302", "DCML501"]
    undeclared = next(d for d in items if d.code == "DCML302")
    assert doc.text_of(undeclared.range) == "thetaa"
    assert undeclared.severity == types.DiagnosticSeverity.Error
    assert undeclared.source == "dcml"
    assert "did you mean `theta`" in undeclared.message
    assert undeclared.data["suggestion"] == "theta"
    unused = next(d for d in items if d.code == "DCML501")
    assert doc.text_of(unused.range) == "unused_a"
    assert unused.severity == types.DiagnosticSeverity.Warning
    assert list(unused.tags) == [types.DiagnosticTag.Unnecessary]
    semi = next(d for d in items if d.code == "DCML104")
    assert semi.range.start.line == 4
    doc.close()


async def test_change_updates_diagnostics(client):
    doc = open_doc(client, BART, "change")
    assert await doc.diagnostics() == []
    at = doc.find("tt_steer_offset / tt_wheel_half_axis")
    doc.edit(at, at + len("tt_steer_offset"), "tt_steer_ofset")
    items = await doc.diagnostics()
    assert codes(items) == ["DCML302", "DCML502"]  # the typo, and the parameter it no longer uses
    doc.edit(at, at + len("tt_steer_ofset"), "tt_steer_offset")
    assert await doc.diagnostics() == []
    doc.close()


class _Corked:
    """A client's writer that keeps what is written until `pop`: messages that arrive together."""

    def __init__(self, writer) -> None:
        self.writer, self.parts = writer, []

    def write(self, data: bytes) -> None:
        self.parts.append(data)

    def pop(self):
        return self.writer.write(b"".join(self.parts))


async def test_burst_of_edits_publishes_the_latest_version(client):
    """Edits that arrive together (here in one write) are one publication, however loaded the
    machine: the server handles what has arrived before its debounce timer can run. (Sent one write
    per keystroke and read line by line, on a loaded machine the timer ran between two of them.)"""
    if client.pull:
        pytest.skip("this client pulls diagnostics")
    doc = open_doc(client, BART, "burst")
    await doc.diagnostics()
    at = doc.find("k = ") + 4
    writer = client.protocol.writer
    client.protocol.writer = corked = _Corked(writer)
    try:
        for ch in "1 + 2 + 3 + 4 + ":  # one keystroke at a time, faster than the debounce
            doc.edit(at, at, ch)
            at += 1
    finally:
        client.protocol.writer = writer
    corked.pop()
    final = await doc.diagnostics()
    assert final == []
    await asyncio.sleep(0.1)
    versions = [p.version for p in client.published[doc.uri]]
    assert versions == [1, doc.version]  # the intermediate versions were dropped, not published
    doc.close()


async def test_edits_sent_apart_publish_in_order_and_end_with_the_latest(client):
    """Keystrokes written one by one: however many are published, never an older version after a
    newer one, and the last is the latest."""
    if client.pull:
        pytest.skip("this client pulls diagnostics")
    doc = open_doc(client, BART, "apart")
    await doc.diagnostics()
    at = doc.find("k = ") + 4
    for ch in "1 + 2 + ":
        doc.edit(at, at, ch)
        at += 1
    assert await doc.diagnostics() == []
    await asyncio.sleep(0.1)
    versions = [p.version for p in client.published[doc.uri]]
    assert versions[-1] == doc.version and versions == sorted(versions)
    doc.close()


async def test_save_republishes(client):
    if client.pull:
        pytest.skip("this client pulls diagnostics")
    doc = open_doc(client, BROKEN, "save")
    await doc.diagnostics()
    count = len(client.published[doc.uri])
    client.text_document_did_save(types.DidSaveTextDocumentParams(text_document=doc.id))
    await asyncio.wait_for(_more(client, doc.uri, count), 10)
    assert codes(client.published[doc.uri][-1].diagnostics) == ["DCML104", "DCML302", "DCML501"]
    doc.close()


async def _more(client, uri, count):
    while len(client.published[uri]) <= count:
        await asyncio.sleep(0.002)


async def test_close_clears_diagnostics(client):
    if client.pull:
        pytest.skip("this client pulls diagnostics")
    doc = open_doc(client, BROKEN, "close")
    assert await doc.diagnostics()
    count = len(client.published[doc.uri])
    doc.close()
    await asyncio.wait_for(_more(client, doc.uri, count), 10)
    assert list(client.published[doc.uri][-1].diagnostics) == []


async def test_pull_diagnostics_with_result_ids(client):
    if not client.pull:
        pytest.skip("this client takes pushed diagnostics")
    doc = open_doc(client, BROKEN, "pull")
    first = await client.text_document_diagnostic_async(types.DocumentDiagnosticParams(text_document=doc.id))
    assert codes(first.items) == ["DCML104", "DCML302", "DCML501"]
    again = await client.text_document_diagnostic_async(
        types.DocumentDiagnosticParams(text_document=doc.id, previous_result_id=first.result_id)
    )
    assert again.kind == "unchanged" and again.result_id == first.result_id
    doc.replace_all(BART)
    after = await client.text_document_diagnostic_async(
        types.DocumentDiagnosticParams(text_document=doc.id, previous_result_id=first.result_id)
    )
    assert after.kind == "full" and list(after.items) == []
    assert client.published.get(doc.uri) is None  # pull clients get no pushes
    doc.close()


async def test_every_model_reports_its_own_errors(client):
    text = BROKEN + "\n" + BART.replace("BEGIN Bart", "BEGIN Bart2").replace("k = tt_steer_offset", "k = kk")
    doc = open_doc(client, text, "two")
    items = await doc.diagnostics()
    assert codes(items) == ["DCML104", "DCML302", "DCML302", "DCML501", "DCML502"]
    assert any(doc.text_of(d.range) == "kk" and d.range.start.line > 7 for d in items)
    doc.close()


async def test_garbage_yields_diagnostics_not_a_crash(client):
    doc = open_doc(client, "BEGIN ;;; ((( END END ; /* never closed", "garbage")
    items = await doc.diagnostics()
    assert items and all(d.source == "dcml" for d in items)
    doc.close()


async def test_published_diagnostics_carry_the_version(client):
    if client.pull:
        pytest.skip("this client pulls diagnostics")
    doc = open_doc(client, BART, "version")
    params = await published(client, doc.uri, 1)
    assert params.version == 1
    doc.close()
