"""The control analysis in the server's child process (`dcml.lsp.analysis_process`): pending →
ready, a replaced model's analysis cancelled (its busy child killed, or let finish when it is
young), a child killed with SIGKILL and the server recovering, the hard timeout, no orphan child
after the server ends, and the fallback to the server's thread when no process can start.

The child runs `analysis_fake` instead of the analysis layer: each analysis waits until the test
releases it (a file), so "pending" is a state the test holds; the fake says which process it ran
in. Waits poll with generous bounds; nothing here measures a time."""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import sys
from collections.abc import AsyncIterator, Awaitable, Callable
from pathlib import Path
from typing import Any

import pytest
from dcml.language.services.hover import ANALYSING
from pytest_lsp import ClientServerConfig, LanguageClient

from .conftest import make_client, seed, start
from .test_analysis_lsp import hover, lens_titles, opened, refreshed, replace

pytestmark = [
    pytest.mark.asyncio,
    pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads processes from /proc (Linux)"),
]

HERE = Path(__file__).resolve().parent
UNICYCLE = seed("unicycle.dcml")
PATIENCE = 90  # seconds: a loaded two-core machine starts interpreters slowly

SCRIPT = """
import os, sys
sys.path.insert(0, {here!r})
sys.path.append(__import__("pathlib").Path({here!r}))  # not a str: the child still gets plain data
os.environ["DCML_FAKE_GATE"] = {gate!r}
os.environ["DCML_FAKE_DEADLINE"] = {deadline!r}
os.environ["DCML_FAKE_PREPARE"] = {prepare!r}
from dcml.lsp import analysis_process
analysis_process.TARGET = {target!r}
analysis_process.RESTART_SPACING = {spacing!r}
analysis_process.GRACE = {grace!r}
analysis_process.PYTHON = {python!r}
analysis_process.STARTUP_TIMEOUT = {startup!r}
from dcml.language import facts
import analysis_fake
facts.register("analysed", analysis_fake.in_thread)  # seen only by the fallback on the server's thread
from dcml.lsp.server import create_server
server = create_server()
server.start_io()
sys.exit(server.exit_code)
"""


class Gate:
    """The fake analyses' files: which started (pid, first rate), and how many are released."""

    def __init__(self, folder: Path) -> None:
        folder.mkdir()
        self.folder = folder

    def started(self) -> list[tuple[int, str]]:
        path = self.folder / "started"
        lines = path.read_text(encoding="utf-8").splitlines() if path.exists() else []
        return [(int(pid), rate) for pid, rate in (line.split(" ", 1) for line in lines)]

    def release(self, count: int) -> None:
        (self.folder / "released").write_text(str(count), encoding="utf-8")


@contextlib.asynccontextmanager
async def session(
    tmp_path: Path,
    *,
    spacing: float = 0.0,
    grace: float = 60.0,
    deadline: float = 5.0,
    python: str = sys.executable,
    target: str = "analysis_fake",
    startup: float = 60.0,
    prepare: float = 0.0,
) -> AsyncIterator[tuple[LanguageClient, Gate]]:
    gate = Gate(tmp_path / "gate")
    script = SCRIPT.format(
        here=str(HERE),
        gate=str(gate.folder),
        deadline=str(deadline),
        spacing=spacing,
        grace=grace,
        python=python,
        target=target,
        startup=startup,
        prepare=str(prepare),
    )
    client = await ClientServerConfig(server_command=[sys.executable, "-c", script], client_factory=make_client).start()
    try:
        await start(client, "visual-studio-code", tmp_path)
        yield client, gate
    finally:
        gate.release(10_000)  # no fake analysis waits any more
        server = server_of(client)
        if parent_of(server.pid) is not None:
            await asyncio.wait_for(client.shutdown_session(), PATIENCE)
        for pid, _ in gate.started():  # a child that outlived its server (a failed test) would hold
            if parent_of(pid) not in (None, server.pid) and is_analysis_child(pid):  # its stderr open
                os.kill(pid, signal.SIGKILL)
        await asyncio.wait_for(client.stop(), PATIENCE)


def server_of(client: LanguageClient) -> asyncio.subprocess.Process:
    return client._server  # type: ignore[attr-defined,return-value]


def parent_of(pid: int) -> int | None:
    """The parent of a live process; None once it is gone (a zombie counts as gone)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    state, ppid = stat.rsplit(")", 1)[1].split()[:2]
    return None if state in ("Z", "X") else int(ppid)


def niceness(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[16])


def is_analysis_child(pid: int) -> bool:
    """Whether the process is an analysis process (not another that got the pid of a dead one)."""
    try:
        return b"dcml.lsp.analysis_child" in Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False


async def eventually(condition: Callable[[], Any] | Callable[[], Awaitable[Any]], what: str) -> Any:
    async def poll() -> Any:
        while True:
            value = condition()
            if asyncio.iscoroutine(value):
                value = await value
            if value:
                return value
            await asyncio.sleep(0.02)

    try:
        return await asyncio.wait_for(poll(), PATIENCE)
    except TimeoutError:
        pytest.fail(f"timed out waiting for {what}")


def logged(client: LanguageClient, needle: str) -> bool:
    return any(needle in m.message for m in client.log_messages)


async def started(gate: Gate, count: int) -> list[tuple[int, str]]:
    return await eventually(lambda: len(gate.started()) >= count and gate.started(), f"{count} analyses to start")


# -- pending → ready ---------------------------------------------------------------------------------


async def test_the_analysis_runs_in_a_child_process_pending_then_ready(tmp_path: Path):
    async with session(tmp_path) as (client, gate):
        doc = await opened(client, UNICYCLE, "pending")
        [(pid, rate)] = await started(gate, 1)
        server = server_of(client).pid
        assert pid != server and parent_of(pid) == server and rate == "d(x) = v * cos(theta)"
        assert niceness(pid) > niceness(server)  # background work: the server gets a shared core first
        assert f"*{ANALYSING}*" in await hover(doc)
        assert (await lens_titles(doc))[-1] == ANALYSING

        before = client.refreshes  # type: ignore[attr-defined]
        gate.release(1)
        await refreshed(client, before)
        text = await hover(doc)
        summary = (await lens_titles(doc))[-1]
        assert summary == f"fake verdict · Unicycle · in process {pid}"
        assert f"**control** · {summary}" in text and "```dcml\nd(x) = v * cos(theta)\n" in text
        assert logged(client, f"the control analysis runs in process {pid} (started in ")


# -- a replaced model ---------------------------------------------------------------------------------


async def test_an_edit_kills_the_child_busy_with_the_old_text_and_a_new_child_analyses_the_new_one(tmp_path: Path):
    async with session(tmp_path, spacing=0.0) as (client, gate):
        doc = await opened(client, UNICYCLE, "cancel")
        [(first, _)] = await started(gate, 1)
        replace(doc, "d(x) = v * cos(theta)", "d(x) = 2 * v * cos(theta)")
        await doc.diagnostics()
        await eventually(lambda: parent_of(first) is None, "the stale analysis's child to be killed")
        assert logged(client, f"stopped the control analysis process {first}: it was analysing `Unicycle`")
        assert ANALYSING in await hover(doc)
        (_, _), (second, rate) = await started(gate, 2)
        assert second != first and rate == "d(x) = 2 * v * cos(theta)"
        gate.release(2)

        async def ready() -> str | None:
            text = await hover(doc)
            return text if "**control**" in text else None

        text = await eventually(ready, "the new text's analysis")
        assert f"in process {second}" in text and "d(x) = 2 * v * cos(theta)" in text


async def test_a_young_child_busy_with_a_stale_job_is_not_restarted(tmp_path: Path):
    async with session(tmp_path, spacing=10_000.0) as (client, gate):  # every child counts as young
        doc = await opened(client, UNICYCLE, "young")
        [(first, _)] = await started(gate, 1)
        replace(doc, "d(x) = v * cos(theta)", "d(x) = 3 * v * cos(theta)")
        await doc.diagnostics()
        assert ANALYSING in await hover(doc)  # the new text is queued behind the stale one
        gate.release(1)  # the stale analysis ends; its answer is dropped
        (_, _), (second, rate) = await started(gate, 2)
        assert second == first and rate == "d(x) = 3 * v * cos(theta)"  # the same child: no restart
        gate.release(2)

        async def ready() -> str | None:
            text = await hover(doc)
            return text if "**control**" in text else None

        text = await eventually(ready, "the new text's analysis")
        assert "d(x) = 3 * v * cos(theta)" in text and "d(x) = v * cos(theta)\n" not in text
        assert not logged(client, "stopped the control analysis process")


# -- failures of the child ----------------------------------------------------------------------------


async def test_a_killed_child_is_logged_and_the_next_request_starts_a_new_one(tmp_path: Path):
    async with session(tmp_path) as (client, gate):
        doc = await opened(client, UNICYCLE, "killed")
        [(first, _)] = await started(gate, 1)
        os.kill(first, signal.SIGKILL)
        await eventually(lambda: logged(client, f"process {first} stopped (killed by SIGKILL)"), "the log of the death")
        text = await hover(doc)  # answered, and asks again
        assert "**model** `Unicycle`" in text and ANALYSING in text
        (_, _), (second, _) = await started(gate, 2)
        assert second != first and parent_of(second) == server_of(client).pid
        gate.release(2)

        async def ready() -> str | None:
            text = await hover(doc)
            return text if "**control**" in text else None

        assert f"in process {second}" in await eventually(ready, "the analysis in the new child")


async def test_a_child_that_does_not_answer_is_killed_and_the_hover_says_why(tmp_path: Path):
    async with session(tmp_path, deadline=0.1, grace=0.5) as (client, gate):  # never released in time
        doc = await opened(client, UNICYCLE, "hung")
        [(pid, _)] = await started(gate, 1)

        async def failed() -> str | None:
            text = await hover(doc)
            return text if "control analysis failed" in text else None

        text = await eventually(failed, "the hard timeout")
        assert "no answer within 0.6 s" in text and ANALYSING not in text
        await eventually(lambda: parent_of(pid) is None, "the hung child to be killed")


# -- the end of the server ------------------------------------------------------------------------------


@pytest.mark.parametrize("ending", ["shutdown and exit", "server killed"])
async def test_no_child_outlives_the_server(tmp_path: Path, ending: str):
    async with session(tmp_path) as (client, gate):
        await opened(client, UNICYCLE, "orphan")
        [(pid, _)] = await started(gate, 1)  # busy: the child is in the middle of an analysis
        server = server_of(client)
        if ending == "server killed":  # as when the editor dies: nothing is said to the server
            server.kill()
            await eventually(lambda: parent_of(server.pid) is None, "the server to die")
        else:
            await client.shutdown_session()
        await eventually(lambda: parent_of(pid) is None, "the child to end with the server")


async def test_the_child_ends_at_shutdown_not_only_at_exit(tmp_path: Path):
    """After `shutdown` the server answers nothing more: a child left running would only cost a core."""
    async with session(tmp_path, grace=10 * PATIENCE) as (client, gate):  # no hard timeout ends it meanwhile
        await opened(client, UNICYCLE, "shutdown")
        [(pid, _)] = await started(gate, 1)  # busy in the middle of an analysis
        await asyncio.wait_for(client.shutdown_async(None), PATIENCE)
        await eventually(lambda: parent_of(pid) is None, "the child to end at shutdown")
        server = server_of(client)
        client.exit(None)
        await eventually(lambda: parent_of(server.pid) is None, "the server to exit")


# -- a slow start ----------------------------------------------------------------------------------------


async def test_a_child_starved_while_starting_is_given_more_time_not_killed(tmp_path: Path):
    """Its start takes four of the server's start-up timeouts but no processor (as a child at a low
    priority on a loaded machine): it is waited for, not killed twice and given up for the thread."""
    async with session(tmp_path, startup=1.0, prepare=4.0) as (client, gate):
        doc = await opened(client, UNICYCLE, "starved")
        [(pid, _)] = await started(gate, 1)
        gate.release(1)

        async def ready() -> str | None:
            text = await hover(doc)
            return text if "**control**" in text else None

        text = await eventually(ready, "the analysis in the slowly started child")
        assert f"fake verdict · Unicycle · in process {pid}" in text
        assert not logged(client, "stopped the control analysis process")
        assert not logged(client, "cannot run in a process of its own")


# -- the fallback ----------------------------------------------------------------------------------------


async def test_without_child_processes_the_analysis_runs_on_the_server_s_thread(tmp_path: Path):
    async with session(tmp_path, python=str(tmp_path / "no-such-python")) as (client, gate):
        doc = await opened(client, UNICYCLE, "fallback")

        async def ready() -> str | None:
            text = await hover(doc)
            return text if "**control**" in text else None

        text = await eventually(ready, "the analysis on the server's thread")
        assert "fake verdict · Unicycle · in the server's thread" in text
        assert logged(client, "the control analysis cannot run in a process of its own")
        assert logged(client, "runs on a thread of the server instead")
        assert gate.started() == []


async def test_a_child_without_the_analysis_layer_turns_the_analysis_off(tmp_path: Path):
    async with session(tmp_path, target="no_such_analysis_layer") as (client, _):
        doc = await opened(client, UNICYCLE, "no-layer")
        reason = "the analysis process has no analysis layer: No module named 'no_such_analysis_layer'"
        await eventually(lambda: logged(client, reason), "the child to say it has no analysis layer")
        text = await hover(doc)
        assert "**model** `Unicycle`" in text and ANALYSING not in text and "**control**" not in text
        assert [t for t in await lens_titles(doc) if not t.startswith(("Generate", "Show"))] == []
