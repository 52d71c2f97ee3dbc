"""The control analysis in the editor: the model hover ("analysing…", then the summary and the velocity
constraints), the verdict lens and its refresh, all computed off the event loop after the
diagnostics, and an edited model never showing its old text's result.

Most tests run a server with a fake "analysed" stage that blocks until the test releases it, so
"pending" is a state the test holds, not a race: the answers that arrive while it is held were
given while the analysis was pending (order of arrival, never wall time). That server analyses on
its stages thread (`analyses.IN_PROCESS`: the fallback when no child process can start); the child
process itself is tested in test_analysis_process.py. The last tests run the real analysis layer
(in the child)."""

from __future__ import annotations

import asyncio
import importlib.util
import sys
from pathlib import Path
from typing import Any

import pytest
import pytest_lsp
from dcml.language.services.hover import ANALYSING
from lsprotocol import types
from pytest_lsp import ClientServerConfig, LanguageClient

from .conftest import TIMEOUT, Doc, make_client, open_doc, seed, start

UNICYCLE = seed("unicycle.dcml")

#: A server whose "analysed" stage is a fake that waits for `test.release`, one model per release.
#: Its result is plain data like the analysis layer's, and tells which model text it was made from.
FAKE_SERVER = """
import sys, threading
from dataclasses import dataclass
from dcml.language import facts
from dcml.lsp import analyses
from dcml.lsp.server import create_server

analyses.IN_PROCESS = True  # the fake stage lives in this process
gate = threading.Semaphore(0)
started = []

@dataclass(frozen=True)
class Fake:
    summary: str
    constraints: tuple
    notes: tuple = ()

def analysed(model):
    rates = tuple(line.strip().rstrip(";") for line in model.text.splitlines() if line.strip().startswith("d("))
    started.append(rates[0])
    if not gate.acquire(timeout=60):
        raise TimeoutError("the test never released the analysis")
    if model.name.startswith("Broken"):
        raise ValueError("the fake analysis fails on purpose")
    return Fake(f"fake verdict · {model.name} · {len(model.text)} characters", rates, ("a fake note",))

facts.register("analysed", analysed)
server = create_server()

@server.command("test.release")
def release(ls, *count):
    for _ in range(count[0] if count else 1):
        gate.release()

@server.command("test.started")
def started_analyses(ls, *args):
    return started

@server.command("test.computed")
def computed(ls, *args):
    return facts.FACTS.computed["analysed"]

@server.command("test.analysed-texts")
def analysed_texts(ls, *args):  # how many model texts the cache of facts holds an analysis for
    return sum("analysed" in entry for entry in facts.FACTS._entries.values())

server.start_io()
sys.exit(server.exit_code)
"""

#: The real server, but with SymPy missing (as in an install without the lsp extra's SymPy).
NO_SYMPY_SERVER = """
import sys
sys.modules["sympy"] = None  # `import sympy` raises ImportError, as when it is not installed
from dcml.lsp.server import create_server
server = create_server()
server.start_io()
sys.exit(server.exit_code)
"""


def config(script: str) -> ClientServerConfig:
    return ClientServerConfig(server_command=[sys.executable, "-c", script], client_factory=make_client)


@pytest_lsp.fixture(config=config(FAKE_SERVER))
async def fake(lsp_client: LanguageClient):
    yield
    await lsp_client.shutdown_session()


@pytest_lsp.fixture(config=config(NO_SYMPY_SERVER))
async def no_sympy(lsp_client: LanguageClient):
    yield
    await lsp_client.shutdown_session()


# -- helpers ---------------------------------------------------------------------------------------


async def command(client: LanguageClient, name: str, *arguments: Any) -> Any:
    return await client.workspace_execute_command_async(
        types.ExecuteCommandParams(command=name, arguments=list(arguments))
    )


async def hover(doc: Doc, needle: str = "BEGIN Unicycle", delta: int = len("BEGIN ")) -> str:
    found = await asyncio.wait_for(
        doc.client.text_document_hover_async(types.HoverParams(text_document=doc.id, position=doc.pos(needle, delta))),
        TIMEOUT,
    )
    assert found is not None
    return found.contents.value


async def lens_titles(doc: Doc) -> list[str]:
    lenses = await doc.client.text_document_code_lens_async(types.CodeLensParams(text_document=doc.id))
    return [lens.command.title for lens in lenses or []]


async def until(condition, what: str) -> Any:
    """Wait (bounded) for `condition()` (a coroutine function) to give something true."""

    async def poll() -> Any:
        while not (value := await condition()):
            await asyncio.sleep(0.01)
        return value

    try:
        return await asyncio.wait_for(poll(), TIMEOUT)
    except TimeoutError:
        pytest.fail(f"timed out waiting for {what}")


async def refreshed(client: LanguageClient, before: int) -> None:
    async def more() -> bool:
        return client.refreshes > before  # type: ignore[attr-defined]

    await until(more, "workspace/codeLens/refresh")


async def opened(client: LanguageClient, text: str, name: str) -> Doc:
    doc = open_doc(client, text, name)
    await doc.diagnostics()  # the analyses are asked for once these are out
    return doc


def replace(doc: Doc, old: str, new: str) -> None:
    at = doc.find(old)
    doc.edit(at, at + len(old), new)


# -- pending → ready ---------------------------------------------------------------------------------


@pytest.mark.asyncio
async def test_hover_and_lens_say_analysing_then_show_the_result_and_the_lens_is_refreshed(fake, tmp_path: Path):
    client = fake
    await start(client, "visual-studio-code", tmp_path)
    doc = await opened(client, UNICYCLE, "pending")
    text = await hover(doc)
    assert "**model** `Unicycle`" in text and f"*{ANALYSING}*" in text
    assert "**control**" not in text
    titles = await lens_titles(doc)
    assert titles[-1] == ANALYSING and "Generate…" in titles

    before = client.refreshes  # type: ignore[attr-defined]
    await command(client, "test.release")
    await refreshed(client, before)
    text = await hover(doc)
    summary = (await lens_titles(doc))[-1]
    assert summary.startswith("fake verdict · Unicycle · ")
    assert f"**control** · {summary}" in text and ANALYSING not in text
    assert "```dcml\nd(x) = v * cos(theta)\nd(y) = v * sin(theta)\nd(theta) = omega\n```" in text
    assert "- a fake note" in text
    assert await command(client, "test.computed") == 1  # hovered twice, lens asked twice: one analysis


@pytest.mark.asyncio
async def test_hover_completion_and_diagnostics_are_answered_while_an_analysis_is_pending(fake, tmp_path: Path):
    client = fake
    await start(client, "visual-studio-code", tmp_path)
    doc = await opened(client, UNICYCLE, "busy")

    async def running() -> list[str]:
        return await command(client, "test.started")

    assert await until(running, "the analysis to start") == ["d(x) = v * cos(theta)"]
    # the analysis is running now, and stays so until released: everything below is answered meanwhile
    assert "**action** `v`" in await hover(doc, "v * cos", 0)
    items = await asyncio.wait_for(
        client.text_document_completion_async(
            types.CompletionParams(text_document=doc.id, position=doc.pos("v * cos"))
        ),
        TIMEOUT,
    )
    assert {"v", "omega", "theta", "cos"} <= {item.label for item in items.items}
    replace(doc, "d(theta) = omega", "d(theta) = 2 * omega")  # typing goes on
    await asyncio.wait_for(doc.diagnostics(), TIMEOUT)
    assert ANALYSING in await hover(doc)
    assert await command(client, "test.computed") == 0  # all of it while the analysis was pending
    await command(client, "test.release", 2)


# -- edits -----------------------------------------------------------------------------------------------


@pytest.mark.asyncio
async def test_an_edit_makes_the_old_result_disappear(fake, tmp_path: Path):
    client = fake
    await start(client, "visual-studio-code", tmp_path)
    doc = await opened(client, UNICYCLE, "edited")
    await command(client, "test.release")

    async def ready() -> bool:
        return "**control**" in await hover(doc)

    await until(ready, "the first analysis")
    old_summary = (await lens_titles(doc))[-1]
    assert old_summary.startswith("fake verdict · Unicycle")

    replace(doc, "d(x) = v * cos(theta)", "d(x) = 2 * v * cos(theta)")
    await doc.diagnostics()
    text = await hover(doc)
    assert ANALYSING in text and "d(x) = v * cos(theta)" not in text and "**control**" not in text
    assert old_summary not in await lens_titles(doc)

    before = client.refreshes  # type: ignore[attr-defined]
    await command(client, "test.release")
    await refreshed(client, before)
    text = await hover(doc)
    assert "d(x) = 2 * v * cos(theta)" in text and "d(x) = v * cos(theta)\n" not in text
    new_summary = (await lens_titles(doc))[-1]
    assert new_summary != old_summary and new_summary.startswith("fake verdict · Unicycle")


@pytest.mark.asyncio
async def test_a_replaced_model_s_queued_analysis_is_dropped(fake, tmp_path: Path):
    client = fake
    await start(client, "visual-studio-code", tmp_path)
    doc = await opened(client, UNICYCLE, "stale")  # text A: its analysis starts and waits

    async def started() -> list[str]:
        return await command(client, "test.started")

    await until(started, "the first analysis")
    replace(doc, "v * cos(theta)", "3 * v * cos(theta)")  # text B: queued behind A by its hover
    await doc.diagnostics()
    assert ANALYSING in await hover(doc)
    replace(doc, "3 * v * cos(theta)", "4 * v * cos(theta)")  # text C replaces B, which is dropped
    await doc.diagnostics()
    before = client.refreshes  # type: ignore[attr-defined]
    await command(client, "test.release", 2)

    async def latest() -> bool:
        return "d(x) = 4 * v * cos(theta)" in await hover(doc)

    await until(latest, "the analysis of the latest text")
    await refreshed(client, before)
    assert await command(client, "test.started") == ["d(x) = v * cos(theta)", "d(x) = 4 * v * cos(theta)"]


@pytest.mark.asyncio
async def test_replaced_models_analyses_are_not_kept(fake, tmp_path: Path):
    client = fake
    await start(client, "visual-studio-code", tmp_path)
    await command(client, "test.release", 1000)  # every analysis done at once
    doc = await opened(client, UNICYCLE, "kept")
    for i in range(12):  # each version analysed (its hover asks), then replaced by the next edit
        replace(doc, "d(theta) = ", f"d(theta) = {i} + ")
        await doc.diagnostics()

        async def ready() -> bool:
            return "**control**" in await hover(doc)

        await until(ready, f"the analysis of version {doc.version}")
    assert len(await command(client, "test.started")) >= 12
    assert await command(client, "test.analysed-texts") <= 2  # the latest (and one in flight): not 12


@pytest.mark.asyncio
async def test_a_failed_analysis_says_why_in_the_hover_and_is_not_retried(fake, tmp_path: Path):
    client = fake
    await start(client, "visual-studio-code", tmp_path)
    doc = await opened(client, UNICYCLE.replace("Unicycle", "BrokenUnicycle"), "broken")
    before = client.refreshes  # type: ignore[attr-defined]
    await command(client, "test.release")
    await refreshed(client, before)  # its "analysing…" lens goes
    text = await hover(doc, "BEGIN BrokenUnicycle")
    assert ANALYSING not in text and "**control**" not in text and "**model** `BrokenUnicycle`" in text
    assert "*control analysis failed: the fake analysis fails on purpose*" in text
    assert ANALYSING not in await lens_titles(doc)
    assert len(await command(client, "test.started")) == 1  # hovered again: not analysed again


# -- clients and settings ----------------------------------------------------------------------------


@pytest.mark.asyncio
async def test_a_client_without_lens_refresh_gets_no_analysing_lens_and_no_refresh(fake, tmp_path: Path):
    client = fake
    await start(client, "neovim", tmp_path)  # code lenses, but no workspace/codeLens/refresh
    doc = await opened(client, UNICYCLE, "nvim")
    assert ANALYSING in await hover(doc)
    titles = await lens_titles(doc)
    assert ANALYSING not in titles and "Generate…" in titles
    await command(client, "test.release")

    async def ready() -> bool:
        return "**control**" in await hover(doc)

    await until(ready, "the analysis")
    assert (await lens_titles(doc))[-1].startswith("fake verdict · Unicycle")
    assert client.refreshes == 0  # type: ignore[attr-defined]  (sending one would fail the test too)


@pytest.mark.asyncio
async def test_the_analysis_setting_turns_it_off(fake, tmp_path: Path):
    client = fake
    await start(client, "visual-studio-code", tmp_path, initialization_options={"analysis": {"enabled": False}})
    doc = await opened(client, UNICYCLE, "off")
    text = await hover(doc)
    assert "**model** `Unicycle`" in text and ANALYSING not in text and "**control**" not in text
    assert [t for t in await lens_titles(doc) if not t.startswith(("Generate", "Show"))] == []
    assert await command(client, "test.started") == []


@pytest.mark.asyncio
async def test_without_sympy_nothing_is_said_about_analysis(no_sympy, tmp_path: Path):
    client = no_sympy
    await start(client, "visual-studio-code", tmp_path)
    doc = await opened(client, UNICYCLE, "no-sympy")
    for _ in range(2):  # before and after the layer's absence is known
        text = await hover(doc)
        assert "**model** `Unicycle`" in text and ANALYSING not in text and "**control**" not in text
        assert [t for t in await lens_titles(doc) if not t.startswith(("Generate", "Show"))] == []


# -- the real analysis layer -------------------------------------------------------------------------

needs_analysis = pytest.mark.skipif(
    importlib.util.find_spec("dcml.analysis") is None, reason="the analysis layer (dcml.analysis) is not there yet"
)


@needs_analysis
@pytest.mark.asyncio(loop_scope="session")
async def test_the_unicycle_s_analysis_in_its_hover_and_lens(client):
    doc = await opened(client, UNICYCLE, "real-unicycle")

    async def ready() -> str | None:
        text = await hover(doc)
        return text if "**control**" in text else None

    text = await until(ready, "the unicycle's analysis")
    assert "nonholonomic" in text and "controllable" in text
    assert "sin(theta) * d(x) - cos(theta) * d(y) = 0" in text
    if client.server_capabilities.code_lens_provider and client.capabilities.text_document.code_lens:  # type: ignore[attr-defined]
        titles = await lens_titles(doc)
        assert "nonholonomic" in titles[-1] and "controllable" in titles[-1]
    doc.close()


def test_the_services_layer_shows_an_analysis_given_as_plain_data():
    from types import SimpleNamespace

    from dcml.language import analyze
    from dcml.language.facts import PENDING
    from dcml.language.services.hover import model_markdown

    model = analyze(UNICYCLE).models[0]
    result = SimpleNamespace(summary="holonomic · rank 2", constraints=("d(x) = 0",), notes=("a note",))
    shown = model_markdown(model, result)
    assert "**control** · holonomic · rank 2" in shown and "```dcml\nd(x) = 0\n```" in shown and "- a note" in shown
    assert f"*{ANALYSING}*" in model_markdown(model, PENDING)
    assert "control" not in model_markdown(model, None) and model_markdown(model) == model_markdown(model, None)
