"""`dcml.simulate`, `dcml.plan` and `dcml.analyze`: motion from the editor (the contract is
`motion_contract`, described in docs/commands.md).

Each run is a child process (`dcml.cli.motion_job`), so SymPy, SciPy and OMPL never hold the server's
interpreter lock: hover and typing are answered meanwhile. The handler checks the arguments and the
output folder on the event loop (`dcml.generate`'s rules: inside a workspace folder only), shows
work-done progress (cancellable), and stops the child when the request is cancelled
($/cancelRequest, the progress's cancel, shutdown): a plan is asked to stop and answers with its
best path so far, the others are ended and answer RequestCancelled. The written plot is then shown
with `window/showDocument` when the client can (and `showDocument` is not turned off)."""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import sys
from pathlib import Path
from typing import Any

from lsprotocol import types
from pygls.exceptions import JsonRpcException, JsonRpcInvalidParams
from pygls.uris import from_fs_path, to_fs_path

from .. import motion_contract as contract
from . import scenario_files, workspace
from .commands import Progress, check_names, local_folder, output_directory
from .server import DcmlServer, RequestFailed

log = logging.getLogger("dcml.lsp")

CHILD = [sys.executable, "-m", "dcml.cli.motion_job"]
#: Seconds a stopped plan has to answer with its best path before it is ended.
STOP_GRACE = 10.0
#: The longest line the child may write (a plot's SVG inside the result).
MAX_LINE = 64 << 20


class RequestCancelled(JsonRpcException):
    CODE = contract.REQUEST_CANCELLED
    MESSAGE = "Request cancelled"


def failed(kind: str, message: str) -> RequestFailed:
    return RequestFailed(message, data={"kind": kind})


def document_text(ls: DcmlServer, uri: str) -> tuple[str, str]:
    """(path on disk, text as the editor has it): the open buffer, else the file."""
    path = to_fs_path(uri)
    if not path:
        raise failed("document", f"{uri}: not a local file")
    doc = ls.document(uri)
    if doc is not None:
        return path, doc.snapshot().text
    if not Path(path).is_file():
        raise failed("document", f"no such document: {uri}")
    return path, Path(path).read_bytes().decode("utf-8", errors="replace")


def scenario_of(ls: DcmlServer, value: dict[str, Any], path: str, plan: bool) -> str:
    """The scenario file to run: the one given (relative to the document), else the model's first
    that can do it (see `scenario_files.best`)."""
    given = value.get("scenario")
    if given is not None:
        try:
            local = Path(local_folder(given))
        except RequestFailed as e:
            raise failed("scenario", str(e).replace("output directory", "scenario")) from None
        scenario = local if local.is_absolute() else Path(path).parent / local
        if not scenario.is_file():
            raise failed("scenario", f"no such scenario file: {scenario}")
        return str(scenario.resolve())
    problems: list[scenario_files.Broken] = []
    model = value["model"]
    found = scenario_files.scenarios(Path(path), [model], workspace.folders(ls), problems)[model]
    chosen = scenario_files.best(found, plan)
    if chosen is not None:
        return str(chosen.path)
    skipped = "".join(f"; {p.message}" for p in problems)
    if found and not plan:  # only plan scenarios: say so, rather than run one and fail on `t_end`
        names = ", ".join(f.path.name for f in found)
        raise failed(
            "scenario",
            f"no scenario for `{model}` can be simulated ({names}: no [simulation] t_end): add a [simulation] "
            f"table with t_end (docs/scenarios.md), or give `scenario`{skipped}",
        )
    raise failed(
        "scenario",
        f"no scenario names the model `{model}`: write a .toml beside the file or under scenarios/ with "
        f'[model] name = "{model}" (docs/scenarios.md), or give `scenario`{skipped}',
    )


class Child:
    """One run of `motion_job`: progress lines to `report`, `stop()` to end it early."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self.process: asyncio.subprocess.Process | None = None
        self.stopped = False

    async def run(self, job: dict[str, Any], report) -> dict[str, Any]:
        self.process = await asyncio.create_subprocess_exec(
            *CHILD,
            stdin=asyncio.subprocess.PIPE,
            stdout=asyncio.subprocess.PIPE,
            stderr=asyncio.subprocess.DEVNULL,
            limit=MAX_LINE,
        )
        assert self.process.stdin is not None and self.process.stdout is not None
        self.process.stdin.write((json.dumps(job) + "\n").encode("utf-8"))
        if self.stopped:  # cancelled while starting
            self.stop()
        answer: dict[str, Any] | None = None
        try:
            async for line in self.process.stdout:
                try:
                    message = json.loads(line)
                except ValueError:
                    log.debug("dcml.%s: not a message: %r", self.kind, line[:200])
                    continue
                if "progress" in message:
                    report(message["progress"], message.get("percentage", 0))
                else:
                    answer = message
        finally:
            await self.process.wait()
        if self.stopped and (answer is None or "result" not in answer or self.kind != "plan"):
            raise RequestCancelled(f"dcml.{self.kind} was cancelled")
        if answer is None:
            raise failed(
                "internal", f"dcml.{self.kind} ended without an answer (exit status {self.process.returncode})"
            )
        if "error" in answer:
            error = answer["error"]
            if error.get("trace"):
                log.error("dcml.%s failed:\n%s", self.kind, error["trace"])
            raise failed(error.get("kind", "internal"), f"dcml.{self.kind} failed: {error['message']}")
        return answer["result"]

    def stop(self) -> None:
        """A plan is asked to stop (it answers with its best path); the others are ended."""
        self.stopped = True
        process = self.process
        if process is None or process.returncode is not None:
            return
        if self.kind == "plan" and process.stdin is not None:
            with contextlib.suppress(Exception):
                process.stdin.write(b"stop\n")
            asyncio.get_running_loop().call_later(STOP_GRACE, self._end)
        else:
            self._end()

    def _end(self) -> None:
        if self.process is not None and self.process.returncode is None:
            with contextlib.suppress(ProcessLookupError):
                self.process.kill()


async def run_command(ls: DcmlServer, command: str, value: dict[str, Any], child: Child, msg_id: Any) -> dict[str, Any]:
    try:
        return await _run(ls, command, value, child)
    except JsonRpcException:
        raise
    except Exception:
        ls.log_exception(command)
        raise failed("internal", f"{command} failed unexpectedly (see the server's log)") from None
    finally:
        ls.protocol.stoppable.pop(msg_id, None)


async def _run(ls: DcmlServer, command: str, value: dict[str, Any], child: Child) -> dict[str, Any]:
    kind = contract.KINDS[command]
    path, text = document_text(ls, value["uri"])
    scenario = scenario_of(ls, value, path, plan=kind == "plan") if kind != "analyze" else None
    _, out_dir = output_directory(ls, value["uri"], value.get("outputDir") or ls.settings.output_directory)
    check_names(contract.outputs(kind, value["model"]), out_dir)
    job = {
        "kind": kind,
        "uri": value["uri"],
        "path": path,
        "text": text,
        "model": value["model"],
        "scenario": scenario,
        "at": value.get("at"),
        "outDir": str(out_dir),
    }
    title = f"{contract.COMMANDS[command]} {value['model']}"
    async with Progress(ls, title, on_cancel=child.stop) as progress:
        result = await child.run(job, progress.report)
    plot = result["files"].get("plot")
    if plot and ls.capability("window.show_document.support", False):
        uri = from_fs_path(plot) or Path(plot).as_uri()
        with contextlib.suppress(Exception):  # showing is a courtesy: the answer stands
            await ls.window_show_document_async(types.ShowDocumentParams(uri=uri, external=False, take_focus=False))
    return result


def _handler(command: str):
    def handler(ls: DcmlServer, *args: Any):
        # a generator: this part runs at once, while the request being handled is this one
        try:
            value = contract.arguments(command, args)
        except contract.BadArguments as e:
            raise JsonRpcInvalidParams(str(e)) from None
        child = Child(contract.KINDS[command])
        msg_id, request = ls.protocol.msg_id, ls.current_request()
        ls.protocol.stoppable[msg_id] = child.stop
        if request is not None:  # shutdown cancels it
            request.add_done_callback(lambda done: child.stop() if done.cancelled() else None)
        return (yield run_command, (ls, command, value, child, msg_id), None)

    handler.__name__ = command.replace(".", "_")
    return handler


def register(server: DcmlServer) -> None:
    for command in contract.COMMANDS:
        server.command(command)(_handler(command))
