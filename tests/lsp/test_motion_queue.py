"""The motion commands' queue (`dcml.lsp.motion_queue`) and the plot shown after the answer, with a
real client and a server whose motion child is `motion_fake` (it records how many of its kind run
beside it, and holds while the test says so): at most `motion.maxProcesses` children at once, FIFO,
supersession of a waiting request, cancellation of a waiting one, progress "queued", every request
answered; and a client that answers `window/showDocument` with null, an error, or never."""

from __future__ import annotations

import asyncio
import atexit
import contextlib
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest
import pytest_lsp
from dcml import motion_contract as contract
from lsprotocol import types
from pygls.exceptions import JsonRpcException
from pygls.protocol import default_converter
from pytest_lsp import ClientServerConfig, LanguageClient
from pytest_lsp.client import DEFAULT_CLIENT_FEATURES, register_lsp_features

from .conftest import _record_diagnostics, _refresh, seed, start

pytestmark = pytest.mark.asyncio(loop_scope="module")

TIMEOUT = 60
FAKE = Path(__file__).resolve().parent / "motion_fake.py"
#: The server, with its motion child replaced by the fake (the one function that starts it).
BOOT = (
    "import asyncio, sys\n"
    "from dcml.lsp import motion\n"
    "async def spawn():\n"
    f"    return await asyncio.create_subprocess_exec(sys.executable, {str(FAKE)!r}, stdin=asyncio.subprocess.PIPE,\n"
    "        stdout=asyncio.subprocess.PIPE, limit=motion.MAX_LINE)\n"
    "motion.spawn = spawn\n"
    "from dcml.lsp.main import main\n"
    "sys.exit(main(['--stdio']))\n"
)
GATE = Path(tempfile.mkdtemp(prefix="dcml-motion-gate-"))
atexit.register(shutil.rmtree, GATE, True)  # (also when no test here started the server)
SCENARIO = '[model]\nname = "DifferentialDrive"\n\n[initial]\nx = 0\ny = 0\ntheta = 0\n\n[simulation]\nt_end = 1\n'


def _show_document(client: LanguageClient, params: types.ShowDocumentParams):
    """What a careless client does with `window/showDocument`: `client.show` says which."""
    client.shown_documents.append(params)
    if client.show == "null":  # type: ignore[attr-defined]
        return None
    if client.show == "error":  # type: ignore[attr-defined]
        error = {"code": -32603, "message": "this client cannot show documents"}
        client.protocol._send_data({"jsonrpc": "2.0", "id": client.protocol.msg_id, "error": error})
    if client.show in ("error", "never"):  # type: ignore[attr-defined]
        client.unanswered = asyncio.get_running_loop().create_future()  # (the test ends it)
        return client.unanswered
    return types.ShowDocumentResult(success=True)


async def _never_blocking(client: LanguageClient, params: types.ShowDocumentParams):
    answer = _show_document(client, params)
    return await answer if isinstance(answer, asyncio.Future) else answer


def _client() -> LanguageClient:
    """`make_client`, with the careless `window/showDocument` above."""
    client = LanguageClient(converter_factory=default_converter)
    client.published, client.refreshes, client.show = {}, 0, "ok"  # type: ignore[attr-defined]
    features = {
        **DEFAULT_CLIENT_FEATURES,
        types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS: _record_diagnostics,
        types.WORKSPACE_CODE_LENS_REFRESH: _refresh,
        types.WINDOW_SHOW_DOCUMENT: _never_blocking,
    }
    register_lsp_features(client, features)
    return client


CONFIG = ClientServerConfig(
    server_command=[sys.executable, "-c", BOOT],
    client_factory=_client,
    server_env={**os.environ, "DCML_MOTION_FAKE_GATE": str(GATE)},
)


@pytest.fixture(scope="module")
def queue_workspace(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("queue").resolve()
    (root / "models").mkdir()
    (root / "models" / "diff.dcml").write_text(seed("differential-drive.dcml"), encoding="utf-8")
    (root / "models" / "one.toml").write_text(SCENARIO, encoding="utf-8")
    (root / "models" / "two.toml").write_text(SCENARIO, encoding="utf-8")
    return root


@pytest_lsp.fixture(config=CONFIG, scope="module")
async def client(lsp_client: LanguageClient, queue_workspace: Path):
    """VS Code's profile (work-done progress, showDocument, code lens refresh), two children at once."""
    lsp_client.set_configuration({"motion": {"maxProcesses": 2}}, section="dcml")
    await start(
        lsp_client, "visual-studio-code", queue_workspace, initialization_options={"motion": {"maxProcesses": 2}}
    )
    try:
        yield
    finally:
        with contextlib.suppress(asyncio.TimeoutError):
            await asyncio.wait_for(lsp_client.shutdown_session(), 10)


@contextlib.contextmanager
def held():
    """The fake runs wait while this lasts."""
    (GATE / "hold").touch()
    try:
        yield
    finally:
        (GATE / "hold").unlink(missing_ok=True)


def started() -> list[dict]:
    path = GATE / "started"
    return [json.loads(line) for line in path.read_text("utf-8").splitlines()] if path.exists() else []


def children_of_the_server(client: LanguageClient) -> int:
    """The server's children that run the fake, from /proc (no psutil)."""
    server = client._server.pid  # type: ignore[attr-defined]
    count = 0
    for entry in Path("/proc").iterdir():
        with contextlib.suppress(OSError, ValueError):
            stat = (entry / "stat").read_text()
            if (
                int(stat[stat.rindex(")") + 2 :].split()[1]) == server
                and FAKE.name.encode() in (entry / "cmdline").read_bytes()
            ):
                count += 1
    return count


def send(client: LanguageClient, arguments: dict, msg_id: int | None = None) -> asyncio.Future:
    params = types.ExecuteCommandParams(command="dcml.simulate", arguments=[arguments])
    if msg_id is None:
        return asyncio.ensure_future(client.workspace_execute_command_async(params))
    return asyncio.ensure_future(
        client.protocol.send_request_async(types.WORKSPACE_EXECUTE_COMMAND, params, msg_id=msg_id)
    )


def messages(client: LanguageClient, tokens) -> list[str]:
    return [getattr(r, "message", None) or "" for t in tokens for r in client.progress_reports[t]]


def queued_reports(client: LanguageClient, before: set) -> int:
    return sum(
        1
        for t in client.progress_reports
        if t not in before and any(m.startswith("queued") for m in messages(client, [t]))
    )


async def until(condition, timeout: float = TIMEOUT) -> None:
    async def wait() -> None:
        while not condition():
            await asyncio.sleep(0.02)

    await asyncio.wait_for(wait(), timeout)


def open_model(client: LanguageClient, root: Path) -> str:
    path = root / "models" / "diff.dcml"
    uri = path.as_uri()
    item = types.TextDocumentItem(uri=uri, language_id="dcml", version=1, text=path.read_text("utf-8"))
    client.text_document_did_open(types.DidOpenTextDocumentParams(text_document=item))
    return uri


async def test_twenty_four_requests_run_at_most_two_children_at_once(client, queue_workspace):
    uri = open_model(client, queue_workspace)
    first = len(started())
    before = set(client.progress_reports)
    with held():
        requests = [
            send(client, {"uri": uri, "model": "DifferentialDrive", "scenario": "one.toml", "outputDir": f"q/{i}"})
            for i in range(24)
        ]
        await until(lambda: len(started()) - first == 2 and queued_reports(client, before) == 22)
        assert children_of_the_server(client) == 2
        hover = await asyncio.wait_for(  # answered while 22 wait and 2 run
            client.text_document_hover_async(
                types.HoverParams(text_document=types.TextDocumentIdentifier(uri), position=types.Position(8, 8))
            ),
            TIMEOUT,
        )
        assert hover is not None
        assert len(started()) - first == 2
    results = await asyncio.wait_for(asyncio.gather(*requests), TIMEOUT)
    assert [r["outputDir"] for r in results] == [str(queue_workspace / "q" / str(i)) for i in range(24)]
    runs = started()[first:]
    assert len(runs) == 24
    assert max(run["running"] for run in runs) == 2  # two at once, never more
    assert sorted(run["outDir"] for run in runs) == sorted(str(queue_workspace / "q" / str(i)) for i in range(24))
    waiting = [t for t in client.progress_reports if t not in before and messages(client, [t])[1].startswith("queued")]
    assert len(waiting) == 22 and all(messages(client, [t])[-1] == "done" for t in waiting)


async def test_a_newer_request_supersedes_a_waiting_one_and_a_cancelled_one_leaves(client, queue_workspace):
    refreshes = client.refreshes
    client.set_configuration({"motion": {"maxProcesses": 1}}, section="dcml")
    client.workspace_did_change_configuration(types.DidChangeConfigurationParams(settings=None))
    await until(lambda: client.refreshes > refreshes)  # the server pulled the setting (and refreshed)
    uri = open_model(client, queue_workspace)
    first = len(started())
    before = set(client.progress_reports)

    def arguments(scenario: str, out: str) -> dict:
        return {"uri": uri, "model": "DifferentialDrive", "scenario": scenario, "outputDir": out}

    with held():
        running = send(client, arguments("one.toml", "s/running"))
        await until(lambda: len(started()) - first == 1)
        older = send(client, arguments("two.toml", "s/two"))
        await until(lambda: queued_reports(client, before) == 1)
        cancelled = send(client, arguments("one.toml", "s/cancelled"), msg_id=9901)
        await until(lambda: queued_reports(client, before) == 2)
        third = send(client, arguments("one.toml", "s/third"))
        await until(lambda: queued_reports(client, before) == 3)
        newer = send(client, arguments("two.toml", "s/two"))
        with pytest.raises(JsonRpcException, match="superseded by a newer request") as caught:
            await asyncio.wait_for(older, TIMEOUT)
        assert caught.value.code == contract.REQUEST_CANCELLED and caught.value.data == {"kind": "superseded"}
        client.protocol.notify(types.CANCEL_REQUEST, types.CancelParams(id=9901))
        with pytest.raises(JsonRpcException, match="cancelled while queued") as caught:
            await asyncio.wait_for(cancelled, TIMEOUT)
        assert caught.value.code == contract.REQUEST_CANCELLED
        assert len(started()) - first == 1
    done = await asyncio.wait_for(asyncio.gather(running, newer, third), TIMEOUT)
    assert [r["outputDir"] for r in done] == [str(queue_workspace / "s" / n) for n in ("running", "two", "third")]
    runs = started()[first:]
    # in the order they came, the newer in the superseded one's place; the cancelled one never ran
    assert [Path(run["outDir"]).name for run in runs] == ["running", "two", "third"]
    assert max(run["running"] for run in runs) == 1
    assert not (queue_workspace / "s" / "cancelled").exists()


@pytest.mark.parametrize("show", ["ok", "null", "error", "never"])
async def test_the_answer_does_not_wait_for_the_client_to_show_the_plot(client, queue_workspace, show):
    client.show = show
    uri = open_model(client, queue_workspace)
    shown, logged = len(client.shown_documents), len(client.log_messages)
    try:
        result = await asyncio.wait_for(
            send(client, {"uri": uri, "model": "DifferentialDrive", "scenario": "one.toml", "outputDir": f"p/{show}"}),
            TIMEOUT,
        )
        assert result["files"]["plot"] == str(queue_workspace / "p" / show / "DifferentialDrive.simulation.svg")
        await until(lambda: len(client.shown_documents) > shown)  # the plot is still offered
        assert client.shown_documents[-1].uri == Path(result["files"]["plot"]).as_uri()
        await asyncio.sleep(0.2)  # the server has seen the client's answer (if any)
        assert [m.message for m in client.log_messages[logged:] if m.type == types.MessageType.Error] == []
    finally:
        client.show = "ok"
        if getattr(client, "unanswered", None) is not None and not client.unanswered.done():
            client.unanswered.cancel()  # the handler ends (pygls cannot end a pending handler at exit)


# -- the queue itself, in process ------------------------------------------------------------------------


async def test_a_turn_given_to_a_request_cancelled_at_that_moment_is_passed_on():
    """No turn is lost: the first holder ends, the next is given the turn and cancelled (shutdown)
    before it runs; the one after it still runs. A raised limit lets the waiting ones in."""
    from dcml.lsp.motion_queue import MotionQueue

    limit = [1]
    queue = MotionQueue(lambda: limit[0])
    order: list[str] = []
    release = asyncio.Event()

    async def job(name: str, hold: bool = False, after=None) -> None:
        async with queue.turn(name, lambda ahead: order.append(f"{name} waits ({ahead} ahead)"), lambda f: None):
            order.append(f"{name} runs")
            if hold:
                await release.wait()
        if after is not None:
            after()  # at once, before the loop runs the one given the turn

    first = asyncio.ensure_future(job("a", hold=True, after=lambda: second.cancel()))
    await asyncio.sleep(0)
    second, third = asyncio.ensure_future(job("b")), asyncio.ensure_future(job("c"))
    await asyncio.sleep(0)
    assert order == ["a runs", "b waits (1 ahead)", "c waits (2 ahead)"] and queue.waiting == 2
    release.set()
    # a's end gave b the turn, and b was cancelled before it ran
    await asyncio.wait_for(asyncio.gather(first, second, third, return_exceptions=True), TIMEOUT)
    assert order[3:] == ["c runs"] and queue.running == 0 and queue.waiting == 0

    release.clear()
    seen: list[int] = []
    holders = [asyncio.ensure_future(job("d", hold=True, after=lambda: seen.append(queue.running)))]
    holders += [asyncio.ensure_future(job(n, hold=True)) for n in ("e", "f")]
    await asyncio.sleep(0)
    assert queue.running == 1 and queue.waiting == 2
    limit[0] = 3  # read when a turn ends
    release.set()
    await asyncio.wait_for(asyncio.gather(*holders), TIMEOUT)
    assert seen == [2]  # d's end let both e and f in
    assert queue.running == 0 and queue.waiting == 0


async def test_a_cancelled_request_is_one_log_line_not_a_traceback(tmp_path: Path):
    """Cancelling (here two motion requests: one waiting, one running) answers RequestCancelled and
    writes no traceback on the server's stderr (pygls wrote one per request: a hundred cancelled
    requests filled a client's unread stderr pipe, and the server blocked on its next line)."""
    from .raw_server import RawServer

    (tmp_path / "diff.dcml").write_text(seed("differential-drive.dcml"), encoding="utf-8")
    uri = (tmp_path / "diff.dcml").as_uri()
    with RawServer() as server:
        params = {"processId": None, "rootUri": tmp_path.as_uri(), "capabilities": {}}
        server.request("init", "initialize", params | {"initializationOptions": {"motion": {"maxProcesses": 1}}})
        server.notify("initialized", {})
        for msg_id in ("running", "waiting"):
            arguments = [{"uri": uri, "model": "DifferentialDrive", "outputDir": msg_id}]
            command = {"command": "dcml.analyze", "arguments": arguments}
            server.send({"jsonrpc": "2.0", "id": msg_id, "method": "workspace/executeCommand", "params": command})
        for msg_id in ("waiting", "running"):
            server.notify("$/cancelRequest", {"id": msg_id})
            assert server.response(msg_id)["error"]["code"] == contract.REQUEST_CANCELLED
        server.request("end", "shutdown")
        server.notify("exit")
        assert server.wait() == 0
        log = server.stderr()
    assert "Traceback" not in log and "Exception occurred" not in log, log
