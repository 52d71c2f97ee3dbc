"""Language server latency (targets and figures in bench/README.md) with a real client over
stdio: `dcml-lsp --stdio` in a child process, driven by pygls' LanguageClient exactly as an editor
would (incremental didChange, pushed diagnostics, completion and hover requests).

    python bench/bench_lsp.py            # all rows
    python bench/bench_lsp.py --quick    # fewer samples
    python bench/bench_lsp.py --hog 8    # beside 8 busy loops the script starts (and stops) itself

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

The server runs with a few stamps (`TRACED`: a wrapper, the server's code untouched): when each
request's or edit's message was read, when its answer was written, and the server's processor time
between; so each row also says how much of the latency is the server's (its wall and processor
time) and how much is the way there and back (pipes, both processes' turn on a core, the client's
JSON). With `--hog N`, N busy loops (`stress-ng --cpu N` where installed) run beside the bench
from the start to the end, whatever ends it; the load average sampled meanwhile is printed.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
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


#: The server, with stamps: `python -c TRACED` runs `dcml-lsp --stdio` and writes one line per
#: request or edit read ("in KEY wall cpu") and per answer or diagnostics written ("out KEY wall
#: cpu") to the file named by DCML_BENCH_TRACE (wall: perf_counter, the same clock in both processes
#: on Linux, an answer's as its bytes go into the pipe; cpu: the server process's processor time).
#: KEY: a request's id, or an edit's / a publication's "uri version".
TRACED = """
import os, sys, time
from dcml.lsp import framing, main, server
from pygls.io_ import StdoutWriter
trace = open(os.environ["DCML_BENCH_TRACE"], "w", buffering=1)
wall, cpu = time.perf_counter, time.process_time
read, writing = [0.0, 0.0], [0.0]
parse, handle, send = framing.parse, server.DcmlProtocol.handle_message, server.DcmlProtocol._send_data
def stamped_parse(framer, body):
    read[:] = wall(), cpu()
    return parse(framer, body)
def key_of(message):
    method, msg_id = getattr(message, "method", None), getattr(message, "id", None)
    if method == "textDocument/didChange":
        return f"{message.params.text_document.uri} {message.params.text_document.version}"
    return str(msg_id) if msg_id is not None and method else None
def stamped_handle(self, message):
    key = key_of(message)
    if key is not None:
        trace.write(f"in {key} {read[0]:.6f} {read[1]:.6f}\\n")
    return handle(self, message)
write = StdoutWriter.write
def stamped_write(self, data):
    writing[0] = wall()  # (after the write the client may run first, and the server wait for a core)
    write(self, data)
def stamped_send(self, data):
    writing[0] = 0.0
    send(self, data)
    method, msg_id = getattr(data, "method", None), getattr(data, "id", None)
    if method == "textDocument/publishDiagnostics":
        key = f"{data.params.uri} {data.params.version}"
    elif method is None and msg_id is not None:
        key = str(msg_id)
    else:
        return
    trace.write(f"out {key} {writing[0] or wall():.6f} {cpu():.6f}\\n")
framing.parse, server.DcmlProtocol.handle_message, server.DcmlProtocol._send_data = (
    stamped_parse, stamped_handle, stamped_send)
StdoutWriter.write = stamped_write
sys.exit(main.main(["--stdio"]))
"""


def p95(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(0.95 * (len(ordered) - 1)))]


class Bench:
    def __init__(self, trace: Path, server_path: str | None = None) -> None:
        self.client = LanguageClient("dcml-bench", "1")
        self.trace, self.server_path = trace, server_path
        self.arrived: dict[tuple[str, int | None], float] = {}
        #: (uri, version) → the future its diagnostics' arrival sets (no polling: the client
        #: competes for the same cores as the server, and a loop waking every half millisecond
        #: is a process that never sleeps)
        self.awaited: dict[tuple[str, int | None], asyncio.Future] = {}
        #: each sample: (key of its message in the server's trace, sent, answered; perf_counter),
        #: the client's processor time over it, and the row it belongs to
        self.sent: list[tuple[str, float, float, float, str]] = []
        self.ids = 0
        self.versions: dict[str, int] = {}
        self.starts: list[tuple[int, float]] = []  # the analysis process's (pid, start-up seconds)
        self.logs: list[str] = []  # the server's log lines

        @self.client.feature(types.TEXT_DOCUMENT_PUBLISH_DIAGNOSTICS)
        def published(params: types.PublishDiagnosticsParams) -> None:
            key = (params.uri, params.version)
            self.arrived[key] = time.perf_counter()
            waiting = self.awaited.pop(key, None)
            if waiting is not None and not waiting.done():
                waiting.set_result(None)

        @self.client.feature(types.WINDOW_LOG_MESSAGE)
        def logged(params: types.LogMessageParams) -> None:
            self.logs.append(params.message)
            if found := STARTED.search(params.message):
                self.starts.append((int(found[1]), float(found[2])))

    async def start(self, root: Path, **options) -> None:
        env = {**os.environ, "DCML_BENCH_TRACE": str(self.trace)}
        if self.server_path:  # another tree's server (and analysis process), to compare two in one session
            env["PYTHONPATH"] = os.pathsep.join(filter(None, [self.server_path, env.get("PYTHONPATH")]))
        await self.client.start_io(sys.executable, "-c", TRACED, env=env)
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
        key = (uri, version)
        if key not in self.arrived:
            waiting = self.awaited.setdefault(key, asyncio.get_running_loop().create_future())
            try:
                await asyncio.wait_for(waiting, timeout)
            except TimeoutError:
                raise TimeoutError(f"no diagnostics for {uri} version {version}") from None
        return self.arrived[key]

    async def open(self, uri: str, text: str) -> float:
        self.versions[uri] = 1
        start = time.perf_counter()
        self.client.text_document_did_open(
            types.DidOpenTextDocumentParams(types.TextDocumentItem(uri=uri, language_id="dcml", version=1, text=text))
        )
        return await self.diagnostics(uri, 1, timeout=120) - start

    async def change(self, uri: str, line: int, column: int, old: int, new: str, row: str = "") -> float:
        """Replace `old` characters at (line, column) by `new`; seconds until its diagnostics arrive."""
        self.versions[uri] += 1
        version = self.versions[uri]
        edit = types.TextDocumentContentChangePartial(
            range=types.Range(types.Position(line, column), types.Position(line, column + old)), text=new
        )
        start, cpu = time.perf_counter(), time.process_time()
        self.client.text_document_did_change(
            types.DidChangeTextDocumentParams(types.VersionedTextDocumentIdentifier(version=version, uri=uri), [edit])
        )
        end = await self.diagnostics(uri, version)
        self.sent.append((f"{uri} {version}", start, end, time.process_time() - cpu, row))
        return end - start

    async def request(self, method: str, params: object, row: str) -> tuple[float, object]:
        """Send a request (with an id of ours, to find it in the server's trace); its seconds and answer."""
        self.ids += 1
        msg_id = f"bench-{self.ids}"
        start, cpu = time.perf_counter(), time.process_time()
        result = await self.client.protocol.send_request_async(method, params, msg_id=msg_id)
        end = time.perf_counter()
        self.sent.append((msg_id, start, end, time.process_time() - cpu, row))
        return end - start, result

    def split(self, row: str) -> dict[str, list[float]] | None:
        """The row's samples split by the server's trace: "server" (message read → answer
        written, wall), "server cpu" (the server's processor time meanwhile), "around" (the rest:
        pipes, waiting for a core on both sides, the client's JSON), "client cpu" (the client's
        processor time over the sample). None without a trace."""
        stamps: dict[tuple[str, str], tuple[float, float]] = {}
        with contextlib.suppress(OSError):
            for line in self.trace.read_text(encoding="utf-8").splitlines():
                side, rest = line.split(" ", 1)
                key, wall, cpu = rest.rsplit(" ", 2)
                stamps[(side, key)] = float(wall), float(cpu)
        parts: dict[str, list[float]] = {"server": [], "server cpu": [], "around": [], "client cpu": []}
        for key, start, end, client_cpu, name in self.sent:
            if name != row or ("in", key) not in stamps or ("out", key) not in stamps:
                continue
            (read, cpu_in), (written, cpu_out) = stamps[("in", key)], stamps[("out", key)]
            parts["server"].append(written - read)
            parts["server cpu"].append(cpu_out - cpu_in)
            parts["around"].append((end - start) - (written - read))
            parts["client cpu"].append(client_cpu)
        return parts if parts["server"] else None


async def drain(stream: asyncio.StreamReader) -> None:
    while await stream.read(1 << 16):
        pass


def where(text: str, needle: str, after: int = 0) -> tuple[int, int]:
    offset = text.index(needle, after)
    line = text.count("\n", 0, offset)
    return line, offset - (text.rfind("\n", 0, offset) + 1)


async def edits(bench: Bench, uri: str, text: str, after: int, samples: int, row: str = "") -> list[float]:
    """Type and delete a character inside one equation, waiting for the diagnostics each time."""
    line, column = where(text, "k = tt_steer_offset", after)
    column += len("k = tt_steer_offset")
    times = []
    for i in range(samples):
        inserting = i % 2 == 0
        times.append(await bench.change(uri, line, column, 0 if inserting else 1, "1" if inserting else "", row))
    return times


async def requests(
    bench: Bench, uri: str, text: str, after: int, samples: int, row: str = ""
) -> tuple[list[float], list[float]]:
    """Completion at an operand and hover on a VAR, `samples` of each (rows "`row`completion" and "`row`hover")."""
    doc = types.TextDocumentIdentifier(uri)
    line, column = where(text, "(tt_wheel_radius /2) *", after)
    expression = types.Position(line, column + 1)  # an operand position: every name of the model
    line, column = where(text, "k * sin(phi_front)", after)
    name = types.Position(line, column)
    completion, hover = [], []
    for _ in range(samples):
        seconds, result = await bench.request(
            types.TEXT_DOCUMENT_COMPLETION, types.CompletionParams(doc, expression), f"{row}completion"
        )
        assert result is not None and result.items, "completion returned nothing"
        completion.append(seconds)
        seconds, result = await bench.request(types.TEXT_DOCUMENT_HOVER, types.HoverParams(doc, name), f"{row}hover")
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
        found, more = await requests(bench, uri, text, after, 1, "busy ")
        completion += found
        hover += more
        inserting = i % 2 == 0  # type a character, then delete it
        changes.append(await bench.change(uri, line, column, 0 if inserting else 1, "1" if inserting else "", "busy"))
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
        found, more = await requests(bench, uri, text, after, 1, "queued ")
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


#: One busy loop, which also ends once its parent (the bench, whose pid it is given: the parent may
#: be gone before the loop's interpreter has started) is gone, however that ended.
BUSY_LOOP = "import os, sys\nparent = int(sys.argv[1])\nwhile os.getppid() == parent:\n    for _ in range(10**6): pass"


class Hogs:
    """`count` busy loops beside the bench (`stress-ng --cpu N` if installed, else one Python
    loop each), at the bench's own priority, with the 1-minute load average sampled every
    `every` seconds until they stop. In the bench's session by default; with `session`, in a
    session of their own, as a build started from another terminal is: Linux's autogroups
    (`/proc/sys/kernel/sched_autogroup_enabled`) share the processor between sessions first,
    then between the processes of each, so busy loops in the server's own session compete with
    it directly, and those of another session mostly with each other. A context manager: they
    stop at its end, whatever ends it (an exception, Ctrl-C); a loop also ends by itself if the
    bench dies (SIGKILL)."""

    def __init__(self, count: int, every: float = 5.0, session: bool = False) -> None:
        self.count, self.every, self.session = count, every, session
        self.processes: list[subprocess.Popen] = []
        self.loads: list[tuple[float, float]] = []  # (perf_counter, 1-minute load average)
        self._stop = threading.Event()
        self._sampler = threading.Thread(target=self._sample, name="bench-load", daemon=True)

    def __enter__(self) -> Hogs:
        if self.count:
            try:
                if shutil.which("stress-ng"):
                    command = ["stress-ng", "--cpu", str(self.count), "--quiet"]
                    self.processes.append(subprocess.Popen(command, start_new_session=self.session))
                else:
                    for _ in range(self.count):
                        command = [sys.executable, "-c", BUSY_LOOP, str(os.getpid())]
                        self.processes.append(subprocess.Popen(command, start_new_session=self.session))
            except BaseException:
                self.stop()
                raise
        self._sampler.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def stop(self) -> None:
        self._stop.set()
        for process in self.processes:
            with contextlib.suppress(OSError):
                process.terminate()
        for process in self.processes:
            try:
                process.wait(5)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        self.processes.clear()

    def _sample(self) -> None:
        while True:
            self.loads.append((time.perf_counter(), os.getloadavg()[0]))
            if self._stop.wait(self.every):
                return

    def settle(self, level: float, limit: float = 120.0) -> None:
        """Wait until the 1-minute load average reaches `level` (it lags the hogs by about a
        minute), at most `limit` seconds."""
        deadline = time.perf_counter() + limit
        while os.getloadavg()[0] < level and time.perf_counter() < deadline:
            time.sleep(1.0)

    def during(self, start: float, end: float) -> tuple[float, float] | None:
        """The lowest and highest load average sampled between two perf_counter times."""
        seen = [load for at, load in self.loads if start <= at <= end]
        return (min(seen), max(seen)) if seen else None


def uptime() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f}, {five:.2f}, {fifteen:.2f}"


SPLITS: list[tuple[str, dict[str, list[float]]]] = []  # (row's name, its samples split by the trace)


def report(
    name: str,
    times: list[float],
    target: float | None,
    baseline: list[float] | None = None,
    split: dict[str, list[float]] | None = None,
) -> None:
    median, high = statistics.median(times) * 1000, p95(times) * 1000
    verdict = "" if target is None else ("✓" if high <= target else "✗")
    limit = f"≤ {target:g}" if target else "—"
    ratio = f" | {high / (p95(baseline) * 1000):.2f}×" if baseline else ""
    print(f"| {name} | {median:.1f} | {high:.1f} | {limit} | {verdict}{ratio} |", flush=True)
    if split is not None:
        SPLITS.append((name, split))


def report_splits() -> None:
    """Where each row's time went (median / p95, ms), from the server's trace."""
    if not SPLITS:
        return
    print("where the time went (median / p95 ms): the server (message read → answer written), its processor")
    print(
        "time meanwhile, the rest (pipes, each side's wait for a core, the client's JSON), the client's processor time"
    )
    print("| what | server | server cpu | around | client cpu |")
    print("|---|---|---|---|---|")
    for name, split in SPLITS:
        cells = [f"{statistics.median(v) * 1000:.1f} / {p95(v) * 1000:.1f}" for v in split.values()]
        print(f"| {name} | {' | '.join(cells)} |")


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


def row_report(bench: Bench, hogs: Hogs, row: str, name: str, times, target, baseline=None) -> None:
    """One row of the table (see `report`), with the load average sampled while it ran."""
    spans = [(start, end) for _, start, end, _, r in bench.sent if r == row]
    load = hogs.during(min(s for s, _ in spans) - hogs.every, max(e for _, e in spans)) if spans else None
    if load is not None:
        name = f"{name} (load {load[0]:.1f}–{load[1]:.1f})"
    report(name, times, target, baseline, bench.split(row))


async def run(args: argparse.Namespace, hogs: Hogs) -> None:
    samples = 20 if args.quick else 60
    big = large_document(10_000)
    middle = len(big) // 2
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        bench = Bench(root / "trace.txt", args.server_path)
        await bench.start(root, initialization_options={"analysis": {"enabled": False}})
        busy_hover: list[float] = []
        try:
            bart_uri, big_uri = (root / "bart.dcml").as_uri(), (root / "large.dcml").as_uri()
            await bench.open(bart_uri, bart())
            await edits(bench, bart_uri, bart(), 0, 5)  # warm up
            bart_times = await edits(bench, bart_uri, bart(), 0, samples, "bart")
            cold = await bench.open(big_uri, big)
            await edits(bench, big_uri, big, middle, 3)
            big_times = await edits(bench, big_uri, big, middle, samples, "large")
            completion, hover = await requests(bench, big_uri, big, middle, samples)
            if not args.baseline_only:
                queued_completion, queued_hover, most = await while_queued(bench, root, big_uri, big, middle, samples)
                # the control analysis on: a second copy of the large document, whose models' analyses
                # then run in the server's analysis process while the requests below are answered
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
        if hogs.count:
            low, high = hogs.during(0.0, time.perf_counter()) or (0.0, 0.0)
            every = f"1-minute load average sampled every {hogs.every:g} s"
            where = "a session of their own" if hogs.session else "the bench's session"
            print(f"beside {hogs.count} busy loops in {where}; {every}: {low:.1f}–{high:.1f}")
        print(f"at the end: {uptime()}")
        print("| what | median ms | p95 ms | target p95 ms | |")
        print("|---|---|---|---|---|")
        row_report(bench, hogs, "bart", "didChange → publishDiagnostics, BART", bart_times, TARGETS["bart"])
        name = "didChange → publishDiagnostics, one model of the 10,000-line document"
        row_report(bench, hogs, "large", name, big_times, TARGETS["large"])
        row_report(bench, hogs, "completion", "completion, 10,000-line document", completion, TARGETS["completion"])
        row_report(bench, hogs, "hover", "hover, 10,000-line document", hover, TARGETS["hover"])
        if args.baseline_only:
            report_splits()
            return
        queued = "while 100 dcml.simulate requests are queued"
        name = f"completion, 10,000-line document, {queued}"
        row_report(bench, hogs, "queued completion", name, queued_completion, TARGETS["completion"])
        name = f"hover, 10,000-line document, {queued}"
        row_report(bench, hogs, "queued hover", name, queued_hover, TARGETS["hover"])
        print(f"(motion children seen at once meanwhile: at most {most})")
        if not busy_hover:
            print("(no sample while an analysis ran: is SymPy installed, and the analysis layer there?)")
            report_splits()
            return
        print(f"while the control analyses of {LARGEST.name} and of a fresh copy's first models ran: {len(busy_hover)}")
        print("samples per row; ratio: p95 over the same row's p95 without the analysis (above)")
        print("| what | median ms | p95 ms | target p95 ms | | ratio |")
        print("|---|---|---|---|---|---|")
        busy = "while an analysis runs"
        name = f"completion, 10,000-line document, {busy}"
        row_report(bench, hogs, "busy completion", name, busy_completion, TARGETS["completion"], completion)
        name = f"hover, 10,000-line document, {busy}"
        row_report(bench, hogs, "busy hover", name, busy_hover, TARGETS["hover"], hover)
        name = f"didChange → publishDiagnostics, one model, {busy}"
        row_report(bench, hogs, "busy", name, busy_changes, TARGETS["large"], big_times)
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
        report_splits()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer samples")
    parser.add_argument("--hog", type=int, default=0, metavar="N", help="run N busy loops beside the bench")
    parser.add_argument(
        "--hog-session", action="store_true", help="the busy loops in a session of their own (another terminal's)"
    )
    parser.add_argument(
        "--server-path", metavar="DIR", help="run the server from this source folder (e.g. another worktree's server/)"
    )
    parser.add_argument(
        "--baseline-only", action="store_true", help="only the first rows (no queued simulations, no analysis)"
    )
    args = parser.parse_args()
    if args.hog < 0:
        parser.error("--hog takes a number of busy loops, 0 or more")
    # SIGTERM ends the bench as Ctrl-C does, so the busy loops are stopped on the way out
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    print(f"at the start: {uptime()}", flush=True)
    with Hogs(args.hog, session=args.hog_session) as hogs:
        if args.hog:
            hogs.settle(args.hog)
            print(f"{args.hog} busy loops started; {uptime()}", flush=True)
        asyncio.run(run(args, hogs))


if __name__ == "__main__":
    main()
