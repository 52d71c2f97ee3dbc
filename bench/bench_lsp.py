"""Language server latency (targets and figures in bench/README.md) with a real client over
stdio: `dcml-lsp --stdio` in a child process, driven by pygls' LanguageClient exactly as an editor
would (incremental didChange, pushed diagnostics, completion and hover requests).

    python bench/bench_lsp.py            # all rows
    python bench/bench_lsp.py --quick    # fewer samples

Latencies are wall-clock from sending a message to receiving its answer, debounce included. The
first rows run with the control analysis switched off (setting `dcml.analysis.enabled`): they are
the baseline of the last ones, taken in the same run with it on, while the server's analysis process
analyses the largest example and then the first models of a fresh copy of the large document. The
ratio column compares each of those with its baseline (the machine may be shared: the ratio is the
figure that means something there). The analysis process's start-up (the cost of a restart) is
taken from the server's log; those rows wait for it to be ready first (on a loaded machine its
start-up, at a low priority, takes tens of seconds). Two rows take completion and hover while 100
`dcml.simulate` requests (each its own output folder) wait in the server's motion queue, with the
most motion children seen at once (from /proc); the requests are then cancelled.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import os
import re
import signal
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from corpus import EXAMPLES, bart, large_document
from dcml.lsp.analysis_process import STARTUP_LIMIT
from lsprotocol import types
from pygls.lsp.client import LanguageClient

TARGETS = {"bart": 30.0, "large": 100.0, "completion": 20.0, "hover": 20.0}  # p95 in ms, the targets in bench/README.md
ANALYSING = "analysing…"  # what a model's hover says while its control analysis runs
LARGEST = EXAMPLES / "extensions.dcml"  # the largest example (SlopeRover)
#: The server's log line when its analysis process is ready: its pid and start-up time.
STARTED = re.compile(r"the control analysis runs in process (\d+) \(started in ([\d.]+) s\)")
#: The server's log lines when it analyses on its own thread instead.
FALLBACK = ("cannot run in a process of its own", "runs on a thread of the server instead")


def p95(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(0.95 * (len(ordered) - 1)))]


class Bench:
    def __init__(self) -> None:
        self.client = LanguageClient("dcml-bench", "1")
        self.arrived: dict[tuple[str, int | None], float] = {}
        self.versions: dict[str, int] = {}
        self.starts: list[tuple[int, float]] = []  # the analysis process's (pid, start-up seconds)
        self.logs: list[str] = []  # the server's log lines

        @self.client.feature(types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
        def published(params: types.PublishDiagnosticsParams) -> None:
            self.arrived[(params.uri, params.version)] = time.perf_counter()

        @self.client.feature(types.WINDOW_LOG_MESSAGE)
        def logged(params: types.LogMessageParams) -> None:
            self.logs.append(params.message)
            if found := STARTED.search(params.message):
                self.starts.append((int(found[1]), float(found[2])))

    async def start(self, root: Path, **options) -> None:
        await self.client.start_io(sys.executable, "-m", "dcml.lsp", "--stdio")
        # pygls' client pipes the server's stderr and never reads it: once the pipe is full, the
        # server blocks on its next log line. Read it (and drop it).
        self.drain = asyncio.ensure_future(drain(self.client._server.stderr))  # type: ignore[union-attr]
        capabilities = types.ClientCapabilities(
            general=types.GeneralClientCapabilities(position_encodings=[types.PositionEncodingKind.Utf16]),
            text_document=types.TextDocumentClientCapabilities(
                synchronization=types.TextDocumentSyncClientCapabilities(did_save=True),
                publish_diagnostics=types.PublishDiagnosticsClientCapabilities(version_support=True),
                completion=types.CompletionClientCapabilities(
                    completion_item=types.ClientCompletionItemOptions(snippet_support=True)
                ),
                hover=types.HoverClientCapabilities(content_format=[types.MarkupKind.Markdown]),
            ),
        )
        await self.client.initialize_async(
            types.InitializeParams(
                capabilities=capabilities,
                root_uri=root.as_uri(),
                workspace_folders=[types.WorkspaceFolder(uri=root.as_uri(), name="bench")],
                **options,
            )
        )
        self.client.initialized(types.InitializedParams())

    async def stop(self) -> None:
        await self.client.shutdown_async(None)
        self.client.exit(None)
        await self.client.stop()

    async def diagnostics(self, uri: str, version: int, timeout: float = 60) -> float:
        deadline = time.perf_counter() + timeout
        while (uri, version) not in self.arrived:
            if time.perf_counter() > deadline:
                raise TimeoutError(f"no diagnostics for {uri} version {version}")
            await asyncio.sleep(0.0005)
        return self.arrived[(uri, version)]

    async def open(self, uri: str, text: str) -> float:
        self.versions[uri] = 1
        start = time.perf_counter()
        self.client.text_document_did_open(
            types.DidOpenTextDocumentParams(types.TextDocumentItem(uri=uri, language_id="dcml", version=1, text=text))
        )
        return await self.diagnostics(uri, 1, timeout=120) - start

    async def change(self, uri: str, line: int, column: int, old: int, new: str) -> float:
        """Replace `old` characters at (line, column) by `new`; seconds until its diagnostics arrive."""
        self.versions[uri] += 1
        version = self.versions[uri]
        edit = types.TextDocumentContentChangePartial(
            range=types.Range(types.Position(line, column), types.Position(line, column + old)), text=new
        )
        start = time.perf_counter()
        self.client.text_document_did_change(
            types.DidChangeTextDocumentParams(types.VersionedTextDocumentIdentifier(version=version, uri=uri), [edit])
        )
        return await self.diagnostics(uri, version) - start

    async def timed(self, request) -> tuple[float, object]:
        start = time.perf_counter()
        result = await request
        return time.perf_counter() - start, result


async def drain(stream: asyncio.StreamReader) -> None:
    while await stream.read(1 << 16):
        pass


def where(text: str, needle: str, after: int = 0) -> tuple[int, int]:
    offset = text.index(needle, after)
    line = text.count("\n", 0, offset)
    return line, offset - (text.rfind("\n", 0, offset) + 1)


async def edits(bench: Bench, uri: str, text: str, after: int, samples: int) -> list[float]:
    """Type and delete a character inside one equation, waiting for the diagnostics each time."""
    line, column = where(text, "k = tt_steer_offset", after)
    column += len("k = tt_steer_offset")
    times = []
    for i in range(samples):
        inserting = i % 2 == 0
        times.append(await bench.change(uri, line, column, 0 if inserting else 1, "1" if inserting else ""))
    return times


async def requests(bench: Bench, uri: str, text: str, after: int, samples: int) -> tuple[list[float], list[float]]:
    doc = types.TextDocumentIdentifier(uri)
    line, column = where(text, "(tt_wheel_radius /2) *", after)
    expression = types.Position(line, column + 1)  # an operand position: every name of the model
    line, column = where(text, "k * sin(phi_front)", after)
    name = types.Position(line, column)
    completion, hover = [], []
    for _ in range(samples):
        seconds, result = await bench.timed(
            bench.client.text_document_completion_async(types.CompletionParams(doc, expression))
        )
        assert result is not None and result.items, "completion returned nothing"
        completion.append(seconds)
        seconds, result = await bench.timed(bench.client.text_document_hover_async(types.HoverParams(doc, name)))
        assert result is not None and "`k`" in result.contents.value, "hover returned nothing"
        hover.append(seconds)
    return completion, hover


async def hover_text(bench: Bench, uri: str, position: types.Position) -> str:
    result = await bench.client.text_document_hover_async(
        types.HoverParams(types.TextDocumentIdentifier(uri), position)
    )
    return result.contents.value if result is not None else ""


async def while_analysing(bench: Bench, uri: str, text: str, samples: int) -> tuple[list[float], ...]:
    """Completion, hover and an edit's diagnostics in the middle of `text` (just opened after the
    largest example: the server analyses that, then the first models of `text`, one after the
    other), each sample taken only while the analysis of the last of them is still pending (its
    model's hover says so)."""
    last = max(text.index(f"BEGIN {name}") for name in ("Bart31", "DifferentialDrive31"))
    line, column = where(text, "BEGIN", last)
    watched = types.Position(line, column + len("BEGIN "))
    after = len(text) // 2
    line, column = where(text, "k = tt_steer_offset", after)
    column += len("k = tt_steer_offset")
    completion, hover, changes = [], [], []
    for i in range(samples):
        if ANALYSING not in await hover_text(bench, uri, watched):
            break
        found, more = await requests(bench, uri, text, after, 1)
        completion += found
        hover += more
        inserting = i % 2 == 0  # type a character, then delete it
        changes.append(await bench.change(uri, line, column, 0 if inserting else 1, "1" if inserting else ""))
    return completion, hover, changes


def motion_children(server_pid: int) -> int:
    """The server's children running a motion job, from /proc (Linux; 0 elsewhere)."""
    count = 0
    with contextlib.suppress(OSError):
        for entry in Path("/proc").iterdir():
            with contextlib.suppress(OSError, ValueError):
                stat = (entry / "stat").read_text()
                if int(stat[stat.rindex(")") + 2 :].split()[1]) == server_pid:
                    count += b"motion_child" in (entry / "cmdline").read_bytes()
    return count


async def while_queued(
    bench: Bench, root: Path, uri: str, text: str, after: int, samples: int, jobs: int = 100
) -> tuple[list[float], list[float], int]:
    """Completion and hover while `jobs` dcml.simulate requests (each its own output folder: none
    supersedes another) wait in the server's queue; the most motion children seen at once. The
    requests are then cancelled ($/cancelRequest) and their answers awaited."""
    model = root / "diff.dcml"
    model.write_text((EXAMPLES / "differential-drive.dcml").read_text("utf-8"), encoding="utf-8")
    scenario = (EXAMPLES / "differential-drive-circle.toml").read_text("utf-8")
    (root / "circle.toml").write_text(scenario.replace("differential-drive.dcml", "diff.dcml"), "utf-8")
    ids = [f"queued-{i}" for i in range(jobs)]
    pending = []
    for i, msg_id in enumerate(ids):
        arguments = {"uri": model.as_uri(), "model": "DifferentialDrive", "scenario": "circle.toml"}
        params = types.ExecuteCommandParams(command="dcml.simulate", arguments=[arguments | {"outputDir": f"q/{i}"}])
        request = bench.client.protocol.send_request_async(types.WORKSPACE_EXECUTE_COMMAND, params, msg_id=msg_id)
        pending.append(asyncio.ensure_future(request))
    server = bench.client._server.pid  # type: ignore[union-attr]
    most = 0
    completion, hover = [], []
    for _ in range(samples):
        most = max(most, motion_children(server))
        found, more = await requests(bench, uri, text, after, 1)
        completion += found
        hover += more
    most = max(most, motion_children(server))
    for msg_id in ids:
        bench.client.protocol.notify(types.CANCEL_REQUEST, types.CancelParams(id=msg_id))
    answers = await asyncio.wait_for(asyncio.gather(*pending, return_exceptions=True), 300)
    done = sum(1 for a in answers if not isinstance(a, BaseException))
    print(f"({jobs} dcml.simulate requests: {done} ran to the end, the others were cancelled while queued)")
    return completion, hover, most


async def analysis_ready(bench: Bench, timeout: float) -> str | None:
    """Wait for the server's analysis process to be ready (its log line): None once it is, else
    what happened instead (the server fell back to its own thread, or the time ran out). On a
    loaded machine its start-up (at a low priority) takes tens of seconds: the rows "while an
    analysis runs" are taken only once it is there."""
    deadline = time.perf_counter() + timeout
    while not bench.starts:
        said = [m for m in bench.logs if any(f in m for f in FALLBACK)]
        if said:
            return f"the server analysed on its own thread: {said[0]}"
        if time.perf_counter() > deadline:
            return f"the analysis process was not ready within {timeout:.0f} s"
        await asyncio.sleep(0.05)
    return None


def report(name: str, times: list[float], target: float | None, baseline: list[float] | None = None) -> None:
    median, high = statistics.median(times) * 1000, p95(times) * 1000
    verdict = "" if target is None else ("✓" if high <= target else "✗")
    limit = f"≤ {target:g}" if target else "—"
    ratio = f" | {high / (p95(baseline) * 1000):.2f}×" if baseline else ""
    print(f"| {name} | {median:.1f} | {high:.1f} | {limit} | {verdict}{ratio} |", flush=True)


async def restart(bench: Bench, uri: str, text: str) -> float | None:
    """Kill the analysis process and hover a model not analysed yet: the server starts a new one
    (lazily, for that request). Its start-up, seconds, from the server's log (None: no process)."""
    if not bench.starts:
        return None
    known = len(bench.starts)
    os.kill(bench.starts[-1][0], signal.SIGKILL)
    line, column = where(text, "BEGIN", text.index("BEGIN Bart40"))
    await asyncio.sleep(0.5)  # the server sees the child's end
    await hover_text(bench, uri, types.Position(line, column + len("BEGIN ")))
    deadline = time.perf_counter() + 120
    while len(bench.starts) == known and time.perf_counter() < deadline:
        await asyncio.sleep(0.05)
    return bench.starts[-1][1] if len(bench.starts) > known else None


async def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer samples")
    args = parser.parse_args()
    samples = 20 if args.quick else 60

    big = large_document(10_000)
    middle = len(big) // 2
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        bench = Bench()
        await bench.start(root, initialization_options={"analysis": {"enabled": False}})
        try:
            bart_uri, big_uri = (root / "bart.dcml").as_uri(), (root / "large.dcml").as_uri()
            await bench.open(bart_uri, bart())
            await edits(bench, bart_uri, bart(), 0, 5)  # warm up
            bart_times = await edits(bench, bart_uri, bart(), 0, samples)
            cold = await bench.open(big_uri, big)
            await edits(bench, big_uri, big, middle, 3)
            big_times = await edits(bench, big_uri, big, middle, samples)
            completion, hover = await requests(bench, big_uri, big, middle, samples)
            queued_completion, queued_hover, most = await while_queued(bench, root, big_uri, big, middle, samples)
            # the control analysis on: a second copy of the large document, whose models' analyses
            # then run on the server's stages thread while the requests below are answered
            bench.client.workspace_did_change_configuration(
                types.DidChangeConfigurationParams(settings={"dcml": {"analysis": {"enabled": True}}})
            )
            await bench.open((root / "largest.dcml").as_uri(), LARGEST.read_text(encoding="utf-8"))
            analysed_uri = (root / "large-analysed.dcml").as_uri()
            await bench.open(analysed_uri, big)
            not_ready = await analysis_ready(bench, STARTUP_LIMIT + 30)
            await asyncio.sleep(0.5)  # the server's pause after typing (0.3 s), then it analyses the first models
            busy_completion, busy_hover, busy_changes = await while_analysing(bench, analysed_uri, big, samples)
            restarted = await restart(bench, analysed_uri, big)
        finally:
            await bench.stop()

    lines, models = big.count("\n"), big.count("BEGIN")
    print(f"documents: BART ({bart().count(chr(10))} lines); large: {lines} lines, {models} models")
    print(f"samples per row: {samples}; large document opened (cold) in {cold * 1000:.0f} ms")
    print("| what | median ms | p95 ms | target p95 ms | |")
    print("|---|---|---|---|---|")
    report("didChange → publishDiagnostics, BART", bart_times, TARGETS["bart"])
    report("didChange → publishDiagnostics, one model of the 10,000-line document", big_times, TARGETS["large"])
    report("completion, 10,000-line document", completion, TARGETS["completion"])
    report("hover, 10,000-line document", hover, TARGETS["hover"])
    queued = "while 100 dcml.simulate requests are queued"
    report(f"completion, 10,000-line document, {queued}", queued_completion, TARGETS["completion"])
    report(f"hover, 10,000-line document, {queued}", queued_hover, TARGETS["hover"])
    print(f"(motion children seen at once meanwhile: at most {most})")
    if not busy_hover:
        print("(no sample while an analysis ran: is SymPy installed, and the analysis layer there?)")
        return
    print(f"while the control analyses of {LARGEST.name} and of a fresh copy's first models ran: {len(busy_hover)}")
    print("samples per row; ratio: p95 over the same row's p95 without the analysis (above)")
    print("| what | median ms | p95 ms | target p95 ms | | ratio |")
    print("|---|---|---|---|---|---|")
    busy = "while an analysis runs"
    report(f"completion, 10,000-line document, {busy}", busy_completion, TARGETS["completion"], completion)
    report(f"hover, 10,000-line document, {busy}", busy_hover, TARGETS["hover"], hover)
    report(f"didChange → publishDiagnostics, one model, {busy}", busy_changes, TARGETS["large"], big_times)
    if bench.starts:
        print(f"analysis process start-up (interpreter + SymPy): {bench.starts[0][1]:.2f} s at first", end="")
        print(f", {restarted:.2f} s when restarted after a kill -9" if restarted is not None else "")
    else:
        print(f"({not_ready})")
    # what the server said of its analysis process besides its start (a stop, a failed analysis, the thread)
    said = [m for m in bench.logs if any(w in m for w in (*FALLBACK, "stopped the control analysis", "failed"))]
    print(f"the server's log on the analysis process: {len(said)} line(s) of a stop, a failure or the thread")
    for line in said[:5]:
        print(f"  {line}")


if __name__ == "__main__":
    asyncio.run(main())
