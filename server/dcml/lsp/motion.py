"""`dcml.simulate`, `dcml.plan`, `dcml.track` and `dcml.analyze`: motion from the editor (the contract is
`motion_contract`, described in docs/commands.md).

Each run is a child process (`dcml.jobs.motion_child`), so SymPy, SciPy and OMPL never hold the server's
interpreter lock: hover and typing are answered meanwhile. At most `motion.maxProcesses` children
run at once; the other requests wait their turn in `motion_queue` (progress "queued"), where a newer
request for the same model and scenario supersedes a waiting one and a cancelled one leaves.

The handler checks the arguments and the output folder on the event loop (`dcml.generate`'s rules:
inside a workspace folder only), shows work-done progress (cancellable), and stops the child when
the request is cancelled ($/cancelRequest, the progress's cancel, shutdown): a plan is asked to
stop and answers with its best path so far, a track with what it tracked (a plan's reference
stopped at its best path, then the law and the loop along it), the others are ended and answer
RequestCancelled. The
written plot is then shown with `window/showDocument` when the client can, after the answer and
without waiting for the client's (a client may answer null, an error, or never)."""

from __future__ import annotations

import asyncio
import contextlib
import functools
import json
import logging
from pathlib import Path
from typing import Any

from lsprotocol import types
from pygls.exceptions import JsonRpcException, JsonRpcInvalidParams
from pygls.uris import from_fs_path, to_fs_path

from .. import motion_contract as contract
from . import isolated, scenario_files, workspace
from .commands import Progress, check_names, local_folder, output_directory
from .motion_queue import MotionQueue, Superseded
from .server import DcmlServer, RequestFailed

log = logging.getLogger("dcml.lsp")

#: The commands asked to stop (they answer `cancelled` with what they have) rather than ended.
STOPPABLE = ("plan", "track")
#: Seconds a stopped plan (or track) has to answer with its best path before it is ended: its check and plot (two
#: drawings of up to 20,000 tree edges) took over 10 s on a loaded machine, and the plan was then lost.
STOP_GRACE = 60.0
#: Seconds the client has to answer `window/showDocument` (the command has its answer already).
SHOW_TIMEOUT = 30.0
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


async def spawn() -> asyncio.subprocess.Process:
    """Start one `motion_job` child (its job is then written to its stdin)."""
    return await asyncio.create_subprocess_exec(
        *isolated.motion_job(),  # nothing of the workspace on its sys.path, nor as its working folder
        cwd=isolated.folder(),
        stdin=asyncio.subprocess.PIPE,
        stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.DEVNULL,
        limit=MAX_LINE,
    )


class Child:
    """One run of `motion_job`: progress lines to `report`, `stop()` to end it early (or, while
    it waits in the queue, to withdraw it)."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self.process: asyncio.subprocess.Process | None = None
        self.stopped = False
        #: The queue's future while the request waits for its turn.
        self.waiting: asyncio.Future[None] | None = None

    async def run(self, job: dict[str, Any], report) -> dict[str, Any]:
        if self.stopped:  # cancelled just as its turn came
            raise RequestCancelled(f"dcml.{self.kind} was cancelled")
        self.process = await spawn()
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
        if self.stopped and (answer is None or "result" not in answer or self.kind not in STOPPABLE):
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
        """A plan or a track is asked to stop (it answers with what it has); the others are ended; a
        request still in the queue leaves it."""
        self.stopped = True
        if self.waiting is not None and not self.waiting.done():
            self.waiting.set_exception(RequestCancelled(f"dcml.{self.kind} was cancelled while queued"))
        process = self.process
        if process is None or process.returncode is not None:
            return
        if self.kind in STOPPABLE and process.stdin is not None:
            with contextlib.suppress(Exception):
                process.stdin.write(b"stop\n")
            asyncio.get_running_loop().call_later(STOP_GRACE, self._end)
        else:
            self._end()

    def _end(self) -> None:
        if self.process is not None and self.process.returncode is None:
            with contextlib.suppress(ProcessLookupError):
                self.process.kill()


async def run_command(
    ls: DcmlServer, queue: MotionQueue, command: str, value: dict[str, Any], child: Child, msg_id: Any
) -> dict[str, Any]:
    try:
        return await _run(ls, queue, command, value, child)
    except Superseded:
        raise RequestCancelled(
            f"{command} was cancelled: superseded by a newer request for `{value['model']}` with the same "
            "scenario (a waiting request is replaced by the newest one)",
            data={"kind": "superseded"},
        ) from None
    except JsonRpcException:
        raise
    except Exception:
        ls.log_exception(command)
        raise failed("internal", f"{command} failed unexpectedly (see the server's log)") from None
    finally:
        ls.protocol.stoppable.pop(msg_id, None)


async def _run(ls: DcmlServer, queue: MotionQueue, command: str, value: dict[str, Any], child: Child) -> dict[str, Any]:
    kind = contract.KINDS[command]
    path, text = document_text(ls, value["uri"])
    scenario = scenario_of(ls, value, path, plan=kind in ("plan", "track")) if kind != "analyze" else None
    _, out_dir = output_directory(ls, value["uri"], value.get("outputDir") or ls.settings.output_directory)
    check_names(contract.outputs(kind, value["model"]).values(), out_dir)  # the file names, not their roles
    job = {
        "kind": kind,
        "uri": value["uri"],
        "path": path,
        "text": text,
        "model": value["model"],
        "scenario": scenario,
        "at": value.get("at"),
        "outDir": str(out_dir),
        "panelWidth": value.get("panelWidth"),
    }
    title = f"{contract.COMMANDS[command]} {value['model']}"
    key = (command, value["uri"], value["model"], scenario, str(out_dir))

    def waiting(future: asyncio.Future[None]) -> None:
        child.waiting = future
        if child.stopped:  # cancelled before it joined the line
            child.stop()

    async with Progress(ls, title, on_cancel=child.stop) as progress:
        queued = functools.partial(_queued, progress)
        async with queue.turn(key, queued, waiting):
            child.waiting = None
            result = await child.run(job, progress.report)
    plot = result["files"].get("plot")
    if plot and ls.capability("window.show_document.support", False):
        show_later(ls, from_fs_path(plot) or Path(plot).as_uri())
    return result


#: The showDocument requests under way (a task is kept until it ends).
_showing: set[asyncio.Task[None]] = set()


def show_later(ls: DcmlServer, uri: str) -> None:
    """Ask the client to show the plot, without the command waiting for it: the command's answer
    goes out at once, whatever the client answers (null, an error, or nothing at all)."""
    task = asyncio.ensure_future(_show(ls, uri))
    _showing.add(task)
    task.add_done_callback(_showing.discard)


async def _show(ls: DcmlServer, uri: str) -> None:
    await asyncio.sleep(0)  # after the command's answer, which is sent when its handler returns
    params = types.ShowDocumentParams(uri=uri, external=False, take_focus=False)
    try:
        answer = await asyncio.wait_for(ls.window_show_document_async(params), SHOW_TIMEOUT)
    except TimeoutError:
        log.info("window/showDocument for %s: no answer within %g s", uri, SHOW_TIMEOUT)
    except Exception as e:  # showing is a courtesy: an error is the client's to say
        log.info("window/showDocument for %s failed: %s", uri, e)
    else:
        if answer is None or not getattr(answer, "success", False):
            log.info("window/showDocument for %s: not shown (%r)", uri, answer)


def _queued(progress: Progress, ahead: int) -> None:
    progress.report(f"queued ({ahead} ahead)", 0)


def _handler(command: str, queue: MotionQueue):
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
        return (yield run_command, (ls, queue, command, value, child, msg_id), None)

    handler.__name__ = command.replace(".", "_")
    return handler


def register(server: DcmlServer) -> None:
    queue = MotionQueue(lambda: server.settings.motion_processes)
    for command in contract.COMMANDS:
        server.command(command)(_handler(command, queue))
