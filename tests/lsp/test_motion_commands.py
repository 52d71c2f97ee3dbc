"""`dcml.simulate`, `dcml.plan`, `dcml.analyze` (the contract in `dcml.lsp.motion_contract`): run in a
child process with work-done progress, cancellable, writing only into the workspace's output
folder; the Simulate/Plan code lenses of models a scenario names; `workspace/didChangeWatchedFiles`."""

from __future__ import annotations

import asyncio
import contextlib
import importlib.util
import os
import re
from pathlib import Path

import pytest
import pytest_lsp
from dcml import motion_contract as contract
from lsprotocol import types
from pygls.exceptions import JsonRpcException
from pytest_lsp import ClientServerConfig, LanguageClient

from .conftest import SERVER, make_client, open_doc, seed, start

pytestmark = pytest.mark.asyncio(loop_scope="module")

TIMEOUT = 60
needs_sim = pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("numpy", "scipy", "matplotlib")), reason="the sim extra"
)
needs_sympy = pytest.mark.skipif(importlib.util.find_spec("sympy") is None, reason="the analysis extra (SymPy)")
DIFF = seed("differential-drive.dcml")
CIRCLE = (Path(__file__).resolve().parents[2] / "examples" / "differential-drive-circle.toml").read_text("utf-8")
#: A run that goes on for minutes (tight tolerances over a long time), for cancelling.
SLOW = """[model]
name = "DifferentialDrive"

[initial]
x = 0
y = 0
theta = 0

[actions]
u_l = 4
u_r = "6 + 0.5 * sin(40 * t)"

[simulation]
t_end = 1e7
dt = 1e5
engine = "scipy"
rtol = 1e-12
atol = 1e-14
"""


@pytest.fixture(scope="module")
def motion_workspace(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("motion").resolve()
    (root / "models").mkdir()
    (root / "models" / "diff.dcml").write_text(DIFF, encoding="utf-8")
    (root / "models" / "circle.toml").write_text(CIRCLE.replace("differential-drive.dcml", "diff.dcml"), "utf-8")
    (root / "models" / "uni.dcml").write_text(seed("unicycle.dcml"), encoding="utf-8")
    (root / "scenarios").mkdir()
    (root / "scenarios" / "slow.toml").write_text(SLOW, encoding="utf-8")
    (root / "escape").symlink_to(tmp_path_factory.mktemp("elsewhere"))
    return root


CONFIG = ClientServerConfig(server_command=SERVER, client_factory=make_client)


@contextlib.asynccontextmanager
async def session(lsp_client: LanguageClient, profile: str, root: Path):
    await start(lsp_client, profile, root)
    try:
        yield
    finally:
        with contextlib.suppress(asyncio.TimeoutError):
            await asyncio.wait_for(lsp_client.shutdown_session(), 10)


@pytest_lsp.fixture(config=CONFIG, scope="module")
async def client(lsp_client: LanguageClient, motion_workspace: Path):
    """Neovim's profile: work-done progress, showDocument, pulled diagnostics."""
    async with session(lsp_client, "neovim", motion_workspace):
        yield


@pytest_lsp.fixture(config=CONFIG, scope="module")
async def push_client(lsp_client: LanguageClient, motion_workspace: Path):
    """Emacs's profile: diagnostics are pushed."""
    async with session(lsp_client, "emacs", motion_workspace):
        yield


@pytest_lsp.fixture(config=CONFIG, scope="module")
async def vscode_client(lsp_client: LanguageClient, motion_workspace: Path):
    """VS Code's profile: code lens refresh."""
    async with session(lsp_client, "visual-studio-code", motion_workspace):
        yield


def open_file(client: LanguageClient, path: Path) -> str:
    uri = path.as_uri()
    item = types.TextDocumentItem(uri=uri, language_id="dcml", version=1, text=path.read_text("utf-8"))
    client.text_document_did_open(types.DidOpenTextDocumentParams(text_document=item))
    return uri


async def run(client: LanguageClient, command: str, *arguments):
    params = types.ExecuteCommandParams(command=command, arguments=list(arguments))
    return await asyncio.wait_for(client.workspace_execute_command_async(params), TIMEOUT)


def errors(client: LanguageClient) -> list[str]:
    return [m.message for m in client.log_messages if m.type == types.MessageType.Error]


# -- arguments --------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("command", "arguments", "complaint"),
    [
        ("dcml.simulate", [], "takes one argument"),
        ("dcml.simulate", [{"uri": "file:///x.dcml"}], "`model` is required"),
        ("dcml.simulate", [{"model": "M"}], "`uri` is required"),
        ("dcml.simulate", [{"uri": "file:///x.dcml", "model": "M", "scenario": 3}], "`scenario` must be"),
        ("dcml.simulate", [{"uri": "file:///x.dcml", "model": "M", "speed": 3}], "unknown argument `speed`"),
        ("dcml.plan", [{"uri": "file:///x.dcml", "model": "M"}], "`scenario` is required"),
        ("dcml.analyze", [{"uri": "file:///x.dcml", "model": "M", "at": [1]}], "`at` must be an object"),
        ("dcml.analyze", [{"uri": "file:///x.dcml", "model": "M", "at": {"x": "one"}}], "`at.x` must be"),
        ("dcml.simulate", [{"uri": "file:///x.dcml", "model": "M", "panelWidth": "wide"}], "`panelWidth` must be"),
        ("dcml.plan", [{"uri": "file:///x.dcml", "model": "M", "scenario": "s", "panelWidth": 1e9}], "from 200 to"),
        ("dcml.analyze", [{"uri": "file:///x.dcml", "model": "M", "panelWidth": 500}], "commands that plot"),
    ],
)
async def test_bad_arguments_are_invalid_params(client, command, arguments, complaint):
    with pytest.raises(JsonRpcException, match=complaint) as caught:
        await run(client, command, *arguments)
    assert caught.value.code == contract.INVALID_PARAMS


async def test_unknown_model_and_missing_scenario_are_request_failed(client, motion_workspace):
    uri = open_file(client, motion_workspace / "models" / "uni.dcml")
    with pytest.raises(JsonRpcException, match="no model `Nope`") as caught:
        await run(client, "dcml.analyze", {"uri": uri, "model": "Nope"})
    assert caught.value.code == contract.REQUEST_FAILED and caught.value.data == {"kind": "document"}
    with pytest.raises(JsonRpcException, match="no scenario names the model `Unicycle`") as caught:
        await run(client, "dcml.simulate", {"uri": uri, "model": "Unicycle"})
    assert caught.value.data == {"kind": "scenario"}


async def test_a_model_with_errors_is_refused_with_its_first_error(client):
    doc = open_doc(client, DIFF.replace("d(x) =", "d(xx) ="), "broken")
    with pytest.raises(JsonRpcException, match=r"fix the errors first: line \d+"):
        await run(client, "dcml.analyze", {"uri": doc.uri, "model": "DifferentialDrive"})
    doc.close()


# -- the output folder ------------------------------------------------------------------------------
@pytest.mark.parametrize("out", ["../outside", "/tmp", "escape/inside-a-link", "https://example.com/x"])
async def test_outputs_stay_inside_the_workspace(client, motion_workspace, out):
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    with pytest.raises(JsonRpcException, match="refused") as caught:
        await run(client, "dcml.analyze", {"uri": uri, "model": "DifferentialDrive", "outputDir": out})
    assert caught.value.code == contract.REQUEST_FAILED
    assert not list(Path(os.readlink(motion_workspace / "escape")).iterdir())


# -- results ----------------------------------------------------------------------------------------
@needs_sympy
async def test_analyze_writes_its_report_and_answers_the_contract(client, motion_workspace):
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    before = set(client.progress_reports)
    result = await run(client, "dcml.analyze", {"uri": uri, "model": "DifferentialDrive", "at": {"theta": 0.5}})
    assert tuple(result) == contract.RESULT_KEYS
    assert result["command"] == "dcml.analyze" and result["model"] == "DifferentialDrive"
    assert result["details"]["verdict"] == "controllable"
    assert result["details"]["linearization"]["at"]["theta"] == 0.5
    report = Path(result["files"]["report"])
    assert report.parent == motion_workspace / "generated"
    assert report.read_text("utf-8").startswith("model DifferentialDrive: ")
    assert result["summary"] in report.read_text("utf-8")
    new = [t for t in client.progress_reports if t not in before]
    assert len(new) == 1
    kinds = [type(r).__name__ for r in client.progress_reports[new[0]]]
    assert kinds[0] == "WorkDoneProgressBegin" and kinds[-1] == "WorkDoneProgressEnd"
    assert client.progress_reports[new[0]][0].cancellable is True


@needs_sim
async def test_simulate_finds_the_scenario_writes_csv_and_svg_and_shows_the_plot(client, motion_workspace):
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    shown = len(client.shown_documents)
    result = await run(client, "dcml.simulate", {"uri": uri, "model": "DifferentialDrive", "outputDir": "out/sim"})
    assert result["scenario"] == str(motion_workspace / "models" / "circle.toml")
    out = motion_workspace / "out" / "sim"
    assert result["outputDir"] == str(out)
    assert result["files"] == {
        "csv": str(out / "DifferentialDrive.simulation.csv"),
        "plot": str(out / "DifferentialDrive.simulation.svg"),
    }
    assert result["svg"].lstrip().startswith("<?xml") and "<svg" in result["svg"]
    assert result["svg"] == (out / "DifferentialDrive.simulation.svg").read_text("utf-8")
    assert "final configuration" in result["summary"]
    assert result["details"]["t_end"] == 16
    assert (out / "DifferentialDrive.simulation.csv").read_text("utf-8").startswith("t,")
    await _until(lambda: len(client.shown_documents) > shown)  # shown after the answer
    assert [d.uri for d in client.shown_documents[shown:]] == [(out / "DifferentialDrive.simulation.svg").as_uri()]


def _svg_width(svg: str) -> float:
    return float(re.search(r'<svg[^>]*\swidth="([\d.]+)pt"', svg).group(1))


@needs_sim
async def test_the_plot_for_the_panel_is_drawn_for_its_width_and_the_file_keeps_its_size(client, motion_workspace):
    """`panelWidth` (VS Code's result panel): the answer's SVG is drawn as wide as the panel (its labels at
    their size there, not scaled to 5 px), the file written keeps the scenario's size (10 inches)."""
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    args = {"uri": uri, "model": "DifferentialDrive", "outputDir": "out/panel", "panelWidth": 480}
    result = await run(client, "dcml.simulate", args)
    written = Path(result["files"]["plot"]).read_text("utf-8")
    assert _svg_width(written) == 720  # 10 in
    assert _svg_width(result["svg"]) == 360  # 480 CSS px: 5 in
    assert result["svg"] != written


@needs_sim
async def test_simulate_uses_the_buffer_not_the_file(client, motion_workspace):
    """An unsaved edit is simulated: here a slower left wheel (the circle gets smaller)."""
    path = motion_workspace / "models" / "diff.dcml"
    uri = open_file(client, path)
    before = await run(client, "dcml.simulate", {"uri": uri, "model": "DifferentialDrive", "outputDir": "out/a"})
    text = path.read_text("utf-8").replace("d(theta) = ", "d(theta) = 2 * ")
    client.text_document_did_change(
        types.DidChangeTextDocumentParams(
            text_document=types.VersionedTextDocumentIdentifier(uri=uri, version=2),
            content_changes=[types.TextDocumentContentChangeWholeDocument(text=text)],
        )
    )
    after = await run(client, "dcml.simulate", {"uri": uri, "model": "DifferentialDrive", "outputDir": "out/b"})
    assert after["details"]["final"]["theta"] != pytest.approx(before["details"]["final"]["theta"])
    client.text_document_did_close(types.DidCloseTextDocumentParams(text_document=types.TextDocumentIdentifier(uri)))


@needs_sim
async def test_a_wrong_scenario_is_reported_by_key(client, motion_workspace):
    bad = motion_workspace / "models" / "bad.toml"
    bad.write_text(CIRCLE.replace("t_end = 16", "t_end = -1"), "utf-8")
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    with pytest.raises(JsonRpcException, match="t_end") as caught:
        await run(client, "dcml.simulate", {"uri": uri, "model": "DifferentialDrive", "scenario": str(bad)})
    assert caught.value.code == contract.REQUEST_FAILED
    bad.unlink()


@needs_sim
async def test_cancel_request_ends_a_running_simulation(client, motion_workspace):
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    arguments = {"uri": uri, "model": "DifferentialDrive", "scenario": "../scenarios/slow.toml", "outputDir": "slow"}
    before = set(client.progress_reports)
    params = types.ExecuteCommandParams(command="dcml.simulate", arguments=[arguments])
    request = asyncio.ensure_future(
        client.protocol.send_request_async(types.WORKSPACE_EXECUTE_COMMAND, params, msg_id=4242)
    )
    await _until(lambda: any("simulating" in _messages(client, t) for t in client.progress_reports if t not in before))
    hover = await asyncio.wait_for(  # the server answers meanwhile: the run is in another process
        client.text_document_hover_async(
            types.HoverParams(text_document=types.TextDocumentIdentifier(uri), position=types.Position(8, 8))
        ),
        10,
    )
    assert hover is not None
    client.protocol.notify(types.CANCEL_REQUEST, types.CancelParams(id=4242))
    with pytest.raises(JsonRpcException, match="cancelled") as caught:
        await asyncio.wait_for(request, TIMEOUT)
    assert caught.value.code == contract.REQUEST_CANCELLED
    assert not (motion_workspace / "slow" / "DifferentialDrive.simulation.csv").exists()
    await asyncio.sleep(0.2)
    assert not [m for m in errors(client) if "cancelled" in m], "a cancellation is not an error to log"


@needs_sim
async def test_the_progress_cancel_ends_a_running_simulation(client, motion_workspace):
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    arguments = {"uri": uri, "model": "DifferentialDrive", "scenario": "../scenarios/slow.toml", "outputDir": "slow"}
    before = set(client.progress_reports)
    request = asyncio.ensure_future(run(client, "dcml.simulate", arguments))
    await _until(lambda: any("simulating" in _messages(client, t) for t in client.progress_reports if t not in before))
    token = next(t for t in client.progress_reports if t not in before)
    client.protocol.notify(types.WINDOW_WORK_DONE_PROGRESS_CANCEL, types.WorkDoneProgressCancelParams(token=token))
    with pytest.raises(JsonRpcException, match="cancelled"):
        await request


def _messages(client: LanguageClient, token) -> str:
    return " ".join(getattr(r, "message", None) or "" for r in client.progress_reports[token])


async def _until(condition, timeout: float = TIMEOUT) -> None:
    async def wait() -> None:
        while not condition():
            await asyncio.sleep(0.05)

    await asyncio.wait_for(wait(), timeout)


# -- lenses -----------------------------------------------------------------------------------------
async def _lenses(client: LanguageClient, uri: str) -> list[types.CodeLens]:
    params = types.CodeLensParams(text_document=types.TextDocumentIdentifier(uri))
    return list(await asyncio.wait_for(client.text_document_code_lens_async(params), TIMEOUT) or [])


def _motion(lenses: list[types.CodeLens]) -> list[tuple[str, str, dict]]:
    return [
        (lens.command.title, lens.command.command, lens.command.arguments[0])
        for lens in lenses
        if lens.command is not None and lens.command.command in contract.COMMANDS
    ]


async def test_simulate_lens_on_a_model_a_scenario_names_and_plan_lens_with_a_plan_table(client, motion_workspace):
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    found = _motion(await _lenses(client, uri))
    scenario = str(motion_workspace / "models" / "circle.toml")
    assert found == [("Simulate", "dcml.simulate", {"uri": uri, "model": "DifferentialDrive", "scenario": scenario})]
    planned = motion_workspace / "scenarios" / "planned.toml"
    planned.write_text('[model]\nname = "DifferentialDrive"\n\n[plan]\n', "utf-8")
    try:
        found = _motion(await _lenses(client, uri))
        assert [(t, c) for t, c, _ in found] == [("Simulate", "dcml.simulate"), ("Plan", "dcml.plan")]
        assert found[1][2]["scenario"] == str(planned)
    finally:
        planned.unlink()
    other = open_file(client, motion_workspace / "models" / "uni.dcml")
    assert _motion(await _lenses(client, other)) == []  # no scenario names Unicycle


async def test_the_lenses_a_user_clicks_come_first_on_a_short_line(vscode_client, motion_workspace):
    """Simulate and Plan first, one "Generate…" (not one lens per target), the verdict label last: before,
    Simulate and Plan were the last of eight lenses and ended up off-screen beside the result panel."""
    client = vscode_client
    planned = motion_workspace / "scenarios" / "planned-order.toml"
    planned.write_text('[model]\nname = "DifferentialDrive"\n\n[plan]\n', "utf-8")
    try:
        uri = open_file(client, motion_workspace / "models" / "diff.dcml")
        lenses = await _lenses(client, uri)
    finally:
        planned.unlink()
    titles = [lens.command.title for lens in lenses]
    assert titles[:4] == ["Simulate", "Plan", "Generate…", "Show generated code"], titles
    assert len(titles) <= 5 and all(lens.command.command for lens in lenses[:4]), titles  # then the verdict label
    assert {lens.range.start.line for lens in lenses} == {lenses[0].range.start.line}
    (generate,) = lenses[2].command.arguments
    assert generate["targets"][0] == generate["target"] and len(generate["targets"]) > 1


async def test_an_unreadable_scenario_is_skipped_alone_and_named_in_the_log(client, motion_workspace):
    """Each bad file is skipped on its own: before, one of them removed every lens of the document."""
    models, scenarios = motion_workspace / "models", motion_workspace / "scenarios"
    bad = {
        scenarios / "deep.toml": ('[model]\nname = "DifferentialDrive"\nx = ' + "[" * 3000 + "]" * 3000).encode(),
        models / "nul.toml": b'[model]\nfile = "diff\\u0000.dcml"\n',
        models / "latin.toml": b'[model]\nname = "Diff\xe9rentialDrive"\n',
        models / os.fsdecode(b"bad\xff.toml"): b"[model]\n",  # a name that is not UTF-8
    }
    uri = open_file(client, models / "diff.dcml")
    before = await _lenses(client, uri)
    logged = len(client.log_messages)
    try:
        for path, data in bad.items():
            path.write_bytes(data)
        after = await _lenses(client, uri)
    finally:
        for path in bad:
            path.unlink()
    assert [lens.command.title for lens in after] == [lens.command.title for lens in before]
    assert _motion(after) == [
        (
            "Simulate",
            "dcml.simulate",
            {"uri": uri, "model": "DifferentialDrive", "scenario": str(models / "circle.toml")},
        )
    ]
    said = "\n".join(m.message for m in client.log_messages[logged:] if m.type == types.MessageType.Warning)
    assert "deep.toml is skipped: it is nested too deeply" in said
    assert "nul.toml is skipped: it names a `[model] file` with a NUL" in said
    assert "latin.toml is skipped: it is not UTF-8 text" in said
    assert "bad\\xff.toml is skipped: it has a name that is not UTF-8" in said
    assert [m for m in client.log_messages[logged:] if m.type == types.MessageType.Error] == []


async def test_the_simulate_lens_and_a_simulate_without_scenario_skip_a_plan_only_scenario(client, motion_workspace):
    """A plan-only scenario sorts first (`a-plan.toml`) but has no [simulation] t_end: Simulate takes
    the next one; Plan takes it. A model with only a plan scenario is told so, without a run."""
    models = motion_workspace / "models"
    plan_only = models / "a-plan.toml"
    plan_only.write_text('[model]\nname = "DifferentialDrive"\n\n[plan]\n', "utf-8")
    uni_plan = models / "uni-plan.toml"
    uni_plan.write_text('[model]\nname = "Unicycle"\n\n[plan]\n', "utf-8")
    try:
        uri = open_file(client, models / "diff.dcml")
        found = {title: arguments["scenario"] for title, _, arguments in _motion(await _lenses(client, uri))}
        assert found == {"Simulate": str(models / "circle.toml"), "Plan": str(plan_only)}
        other = open_file(client, models / "uni.dcml")
        assert [title for title, _, _ in _motion(await _lenses(client, other))] == ["Plan"]
        with pytest.raises(JsonRpcException, match=r"no scenario for `Unicycle` can be simulated \(uni-plan.toml") as e:
            await run(client, "dcml.simulate", {"uri": other, "model": "Unicycle"})
        assert e.value.code == contract.REQUEST_FAILED and e.value.data == {"kind": "scenario"}
    finally:
        plan_only.unlink()
        uni_plan.unlink()


# -- files changed on disk --------------------------------------------------------------------------
async def test_a_file_changed_on_disk_gets_new_diagnostics_and_no_error_is_logged(push_client, motion_workspace):
    client = push_client
    path = motion_workspace / "models" / "closed.dcml"
    path.write_text(DIFF, encoding="utf-8")
    uri = path.as_uri()
    logged = len(errors(client))
    changes = [types.FileEvent(uri=uri, type=types.FileChangeType.Created)]
    client.workspace_did_change_watched_files(types.DidChangeWatchedFilesParams(changes=changes))
    await _until(lambda: uri in client.diagnostics)
    assert list(client.diagnostics[uri]) == []
    path.write_text(DIFF.replace("d(x) =", "d(xx) ="), encoding="utf-8")
    changes = [types.FileEvent(uri=uri, type=types.FileChangeType.Changed)]
    client.workspace_did_change_watched_files(types.DidChangeWatchedFilesParams(changes=changes))
    await _until(lambda: len(client.diagnostics[uri]) > 0)
    assert any("xx" in d.message for d in client.diagnostics[uri])
    path.unlink()
    changes = [types.FileEvent(uri=uri, type=types.FileChangeType.Deleted)]
    client.workspace_did_change_watched_files(types.DidChangeWatchedFilesParams(changes=changes))
    await _until(lambda: list(client.diagnostics[uri]) == [])
    assert errors(client)[logged:] == []


# -- planning ---------------------------------------------------------------------------------------
needs_ompl = pytest.mark.skipif(importlib.util.find_spec("ompl") is None, reason="the plan extra (OMPL)")
PLAN = (Path(__file__).resolve().parents[2] / "examples" / "differential-drive-plan.toml").read_text("utf-8")


@needs_ompl
async def test_plan_writes_its_path_and_plot(client, motion_workspace):
    scenario = motion_workspace / "models" / "room.toml"
    scenario.write_text(PLAN.replace("differential-drive.dcml", "diff.dcml"), "utf-8")
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    try:
        assert ("Plan", "dcml.plan") in [(t, c) for t, c, _ in _motion(await _lenses(client, uri))]
        result = await run(client, "dcml.plan", {"uri": uri, "model": "DifferentialDrive", "scenario": str(scenario)})
    finally:
        scenario.unlink()
    assert tuple(result) == contract.RESULT_KEYS and result["cancelled"] is False
    assert result["details"]["solved"] is True and result["summary"].startswith("DifferentialDrive: solved")
    assert Path(result["files"]["csv"]).read_text("utf-8").startswith("t,")
    assert result["svg"] == Path(result["files"]["plot"]).read_text("utf-8")


@needs_ompl
async def test_a_plan_for_the_panel_is_drawn_for_its_width(client, motion_workspace):
    scenario = motion_workspace / "models" / "room-panel.toml"
    scenario.write_text(PLAN.replace("differential-drive.dcml", "diff.dcml"), "utf-8")
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    try:
        args = {"uri": uri, "model": "DifferentialDrive", "scenario": str(scenario), "panelWidth": 600}
        result = await run(client, "dcml.plan", {**args, "outputDir": "out/plan-panel"})
    finally:
        scenario.unlink()
    assert _svg_width(result["svg"]) == 450  # 600 CSS px: 6.25 in
    assert _svg_width(Path(result["files"]["plot"]).read_text("utf-8")) > 450  # the scenario's size


@needs_ompl
async def test_a_cancelled_plan_answers_with_its_best_path(client, motion_workspace):
    """A goal too tight to reach within the (long) time limit: cancelled, the best path comes back."""
    scenario = motion_workspace / "models" / "tight.toml"
    text = PLAN.replace("differential-drive.dcml", "diff.dcml").replace("time_limit = 3", "time_limit = 600")
    scenario.write_text(text.replace("tolerance = 0.15", "tolerance = 0.0001"), "utf-8")
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    arguments = {"uri": uri, "model": "DifferentialDrive", "scenario": str(scenario), "outputDir": "tight"}
    before = set(client.progress_reports)
    params = types.ExecuteCommandParams(command="dcml.plan", arguments=[arguments])
    request = asyncio.ensure_future(
        client.protocol.send_request_async(types.WORKSPACE_EXECUTE_COMMAND, params, msg_id=4343)
    )
    try:
        await _until(
            lambda: any(len(client.progress_reports[t]) > 2 for t in client.progress_reports if t not in before)
        )
        client.protocol.notify(types.CANCEL_REQUEST, types.CancelParams(id=4343))
        result = await asyncio.wait_for(request, TIMEOUT)
    finally:
        scenario.unlink()
    assert result["cancelled"] is True and result["details"]["stopped"] is True
    assert result["details"]["solved"] is False
    assert (motion_workspace / "tight" / "DifferentialDrive.plan.csv").is_file()
    assert "stopped early" in result["summary"]


async def test_a_changed_scenario_refreshes_the_code_lenses(vscode_client, motion_workspace):
    client = vscode_client
    await asyncio.sleep(1)  # the refresh after the configuration at start is not this one
    before = client.refreshes
    uri = (motion_workspace / "scenarios" / "slow.toml").as_uri()
    changes = [types.FileEvent(uri=uri, type=types.FileChangeType.Changed)]
    client.workspace_did_change_watched_files(types.DidChangeWatchedFilesParams(changes=changes))
    await _until(lambda: client.refreshes > before)
    assert errors(client) == []


# -- tracking ---------------------------------------------------------------------------------------
#: The circle scenario tracked: its schedule is the reference, the loop starts off it (quick: no plan).
TRACKED = CIRCLE.replace("differential-drive.dcml", "diff.dcml") + (
    "\n[track]\noffset = { x = 0.1, y = -0.05, theta = 0.3 }\nsettle = 2\n"
)


def _titles(lenses: list[types.CodeLens]) -> list[str]:
    return [lens.command.title for lens in lenses if lens.command is not None]


async def test_the_track_lens_is_offered_for_a_track_scenario_only_and_follows_plan(vscode_client, motion_workspace):
    """No [track] table, no Track lens; a [track] scenario gets one (with that scenario), after Plan and before
    "Generate…", on the same short line."""
    client = vscode_client
    models = motion_workspace / "models"
    uri = open_file(client, models / "diff.dcml")
    assert "Track" not in _titles(await _lenses(client, uri))
    tracked = models / "tracked.toml"
    tracked.write_text(TRACKED, "utf-8")
    planned = motion_workspace / "scenarios" / "planned-track.toml"
    planned.write_text('[model]\nname = "DifferentialDrive"\n\n[plan]\n', "utf-8")
    try:
        lenses = await _lenses(client, uri)
        other = open_file(client, models / "uni.dcml")
        assert "Track" not in _titles(await _lenses(client, other))  # the scenario names another model
    finally:
        tracked.unlink()
        planned.unlink()
    titles = _titles(lenses)
    assert titles[:5] == ["Simulate", "Plan", "Track", "Generate…", "Show generated code"], titles
    found = dict((t, a) for t, _, a in _motion(lenses))
    assert found["Track"] == {"uri": uri, "model": "DifferentialDrive", "scenario": str(tracked)}
    assert found["Simulate"]["scenario"] == str(models / "circle.toml")  # the first that simulates
    assert {lens.range.start.line for lens in lenses} == {lenses[0].range.start.line}


async def test_track_needs_a_scenario(client):
    with pytest.raises(JsonRpcException, match=r"dcml.track: `scenario` is required \(a scenario file with a \[track"):
        await run(client, "dcml.track", {"uri": "file:///x.dcml", "model": "M"})


@needs_sim
async def test_track_answers_the_summary_and_writes_the_loop_and_its_plot(client, motion_workspace):
    """The lens's command: the summary `dcml track` prints, the closed loop's CSV (with the reference) and the plot
    of the reference and the closed loop, drawn for the panel's width in the answer; progress on the way."""
    scenario = motion_workspace / "models" / "tracked-run.toml"
    scenario.write_text(TRACKED, "utf-8")
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    before = set(client.progress_reports)
    shown = len(client.shown_documents)
    args = {"uri": uri, "model": "DifferentialDrive", "scenario": str(scenario), "outputDir": "out/track"}
    try:
        result = await run(client, "dcml.track", {**args, "panelWidth": 480})
    finally:
        scenario.unlink()
    out = motion_workspace / "out" / "track"
    assert tuple(result) == contract.RESULT_KEYS and result["command"] == "dcml.track" and not result["cancelled"]
    names = {"csv": "DifferentialDrive.track.csv", "plot": "DifferentialDrive.track.svg"}
    assert result["files"] == {role: str(out / name) for role, name in names.items()}
    summary = result["summary"]
    assert summary.startswith("DifferentialDrive (") and "tracked the schedule with a time-varying LQR" in summary
    assert "closed loop to t = 18 s" in summary and "final error:" in summary and "wrote" not in summary
    assert result["details"]["reference"] == "schedule" and result["details"]["plane_error"]["final"] < 1e-3
    header = (out / "DifferentialDrive.track.csv").read_text("utf-8").splitlines()[0].split(",")
    assert "ref.x" in header and "err.theta" in header
    written = (out / "DifferentialDrive.track.svg").read_text("utf-8")
    assert written.lstrip().startswith("<?xml") and _svg_width(written) == 720  # the scenario's 10 inches
    assert _svg_width(result["svg"]) == 360  # 480 CSS px: 5 in
    (token,) = [t for t in client.progress_reports if t not in before]
    assert client.progress_reports[token][0].title == "Track DifferentialDrive"
    assert "simulating the reference" in _messages(client, token)
    await _until(lambda: len(client.shown_documents) > shown)
    assert [d.uri for d in client.shown_documents[shown:]] == [(out / "DifferentialDrive.track.svg").as_uri()]


@needs_ompl
async def test_a_cancelled_track_answers_with_its_plans_best_path_tracked(client, motion_workspace):
    """A [track] along a plan whose goal is too tight to reach: cancelled while the planner works, the plan stops
    at its best path (as a cancelled dcml.plan answers) and the answer is that path tracked, `cancelled`, its
    files written; the server takes the next track at once."""
    scenario = motion_workspace / "models" / "tight-track.toml"
    text = PLAN.replace("differential-drive.dcml", "diff.dcml").replace("time_limit = 3", "time_limit = 120")
    scenario.write_text(text.replace("tolerance = 0.15", "tolerance = 0.0001") + "\n[track]\n", "utf-8")
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    arguments = {"uri": uri, "model": "DifferentialDrive", "scenario": str(scenario), "outputDir": "tight-track"}
    before = set(client.progress_reports)
    params = types.ExecuteCommandParams(command="dcml.track", arguments=[arguments])
    request = asyncio.ensure_future(
        client.protocol.send_request_async(types.WORKSPACE_EXECUTE_COMMAND, params, msg_id=4444)
    )
    try:
        await _until(
            lambda: any("propagations" in _messages(client, t) for t in client.progress_reports if t not in before)
        )
        client.protocol.notify(types.CANCEL_REQUEST, types.CancelParams(id=4444))
        result = await asyncio.wait_for(request, TIMEOUT)
    finally:
        scenario.unlink()
    assert tuple(result) == contract.RESULT_KEYS and result["command"] == "dcml.track"
    assert result["cancelled"] is True
    details = result["details"]
    assert details["reference"] == "plan" and details["plan"]["solved"] is False
    assert "not solved" in details["note"] and details["steps"] > 0
    assert "cancelled: this is what was tracked when the request was cancelled" in result["summary"]
    out = motion_workspace / "tight-track"
    assert result["files"]["csv"] == str(out / "DifferentialDrive.track.csv")
    assert (out / "DifferentialDrive.track.csv").is_file() and result["svg"]
    tracked = motion_workspace / "models" / "tracked-after.toml"
    tracked.write_text(TRACKED, "utf-8")
    try:
        result = await run(client, "dcml.track", {**arguments, "scenario": str(tracked)})
    finally:
        tracked.unlink()
    assert result["details"]["reference"] == "schedule" and result["cancelled"] is False
    await asyncio.sleep(0.2)
    assert not [m for m in errors(client) if "cancelled" in m], "a cancellation is not an error to log"
