"""The control analyses in a child process of the server (`analysis_child`), one at a time.

SymPy is pure Python: on a thread of the server it holds the interpreter lock for most of an
analysis, and hover, completion and diagnostics wait for it. In a process of its own it only takes
a core. Requests and answers are plain data (a model's text and name; the analysis's JSON), one
JSON line each way over the child's stdin and stdout (`subprocess`, not `multiprocessing`: the
child never re-imports the server's `__main__`, and its stdin ending tells it the server is gone).

- The child is isolated from the workspace (`isolated`: `python -I`, a private working folder, the
  server's trusted sys.path).
- The child is started lazily, for the first job (the first diagnostics warm it up), and again
  after it stopped, for the next job. Its start-up (an interpreter, then SymPy) is measured and
  logged: it is the price of a restart.
- A job whose model was replaced is `cancel`led: dropped if queued; if the child is busy with it,
  the child is killed rather than waited for, unless it was started less than `RESTART_SPACING`
  seconds ago (then the job finishes, within its deadline, and its answer is dropped): typing never
  makes the child restart over and over.
- The analysis's deadline bounds the work in the child; the server kills a child that gives no
  answer `GRACE` seconds after it (the job fails with `Failed`), or that does not start within
  `STARTUP_TIMEOUT` (while it has used less than `STARTUP_CPU` of processor, as a child starved by
  a loaded machine has, it is given more time, up to `STARTUP_LIMIT`).
- A child that dies (crash, kill -9) is logged; its job fails with `Lost` (the next request asks
  again, in a new child).
- When no child can be started (the interpreter cannot be run — a sandbox without subprocesses,
  an embedded Python without `sys.executable` — or it dies `MAX_FAILED_STARTS` times in a row
  before it is ready), every job fails with `CannotStart`, and the caller falls back to its thread.

Everything here runs on the event loop, except one reader thread per child, which hands each
line to the loop.
"""

from __future__ import annotations

import asyncio
import atexit
import contextlib
import itertools
import json
import logging
import os
import signal
import subprocess
import sys
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from . import isolated
from .analysis_child import BOOTSTRAP

log = logging.getLogger("dcml.lsp")

#: The interpreter of the child, and the module it runs the analyses with (see `analysis_child`).
PYTHON: str = sys.executable
TARGET: str = "dcml.lsp.analysis_child"
#: Seconds a child must have lived before it is killed for a stale job (else the job is let finish).
RESTART_SPACING: float = 5.0
#: Seconds after the analysis's deadline before the server kills a child that has not answered.
GRACE: float = 20.0
#: Seconds for a child to start (interpreter and SymPy) before it is killed, unless the system
#: says it has used less than `STARTUP_CPU` seconds of processor meanwhile (Linux: /proc): a child
#: starved by a loaded machine (it runs at a lower priority than everything else) is waiting its
#: turn, not stuck, and is given more time, up to `STARTUP_LIMIT` in all.
STARTUP_TIMEOUT: float = 60.0
STARTUP_CPU: float = 30.0
STARTUP_LIMIT: float = 600.0
#: Children dying one after the other before they are ready, before processes are given up.
MAX_FAILED_STARTS: int = 2


class Failed(Exception):
    """The analysis of the model failed (its message says why); asking again would fail again."""


class Lost(Exception):
    """The child stopped during the job (not the model's fault, as far as one can tell)."""


class Unavailable(Exception):
    """The child has no analysis layer (its import failed: the message says why)."""


class CannotStart(Exception):
    """No child process can be run here (the message says why)."""


@dataclass(eq=False)
class _Job:
    id: int
    key: str
    name: str
    text: str
    future: asyncio.Future
    stale: bool = False
    timer: asyncio.TimerHandle | None = None


@dataclass(eq=False)
class _Child:
    popen: subprocess.Popen
    started: float
    ready: bool = False
    retired: bool = False  # killed or given up by the server: its exit is not news
    timer: asyncio.TimerHandle | None = None
    pid: int = field(init=False)

    def __post_init__(self) -> None:
        self.pid = self.popen.pid

    def write(self, message: dict[str, Any]) -> None:
        stdin: IO[bytes] = self.popen.stdin  # type: ignore[assignment]
        stdin.write(json.dumps(message).encode() + b"\n")
        stdin.flush()


class AnalysisProcess:
    def __init__(self, say: Callable[[str], None]) -> None:
        self._say = say  # a log line for the client
        self._child: _Child | None = None
        self._queue: OrderedDict[str, _Job] = OrderedDict()
        self._busy: _Job | None = None
        self._ids = itertools.count(1)
        self._failed_starts = 0
        self._at_exit = False
        #: The analysis's own deadline (said by the child once ready), seconds.
        self.deadline: float | None = None
        #: Why no child can be run (then every job fails with `CannotStart`), or None.
        self.broken: str | None = None
        #: Why the child has no analysis layer, or None.
        self.unavailable: str | None = None
        #: Each child's start-up, seconds (spawn to ready: the cost of a restart).
        self.start_seconds: list[float] = []

    @property
    def pid(self) -> int | None:
        return None if self._child is None else self._child.pid

    # -- jobs -----------------------------------------------------------------------------------
    def submit(self, key: str, name: str, text: str) -> asyncio.Future:
        """The analysis of the model `name` with this text (`key`: the caller's, one job per key):
        a future of its JSON (a dict), or of `Failed`, `Lost`, `Unavailable` or `CannotStart`."""
        future = asyncio.get_running_loop().create_future()
        reason = self.broken or self.unavailable
        if reason is not None:
            future.set_exception((CannotStart if self.broken else Unavailable)(reason))
            return future
        if key in self._queue:
            return self._queue[key].future
        if self._busy is not None and self._busy.key == key and not self._busy.stale:
            return self._busy.future
        self._queue[key] = _Job(next(self._ids), key, name, text, future)
        self._pump()
        return future

    def cancel(self, key: str) -> None:
        """Nobody wants this job any more: dropped if queued; if under way, its child is killed
        (and started again for the next job), unless it started recently (see `RESTART_SPACING`)."""
        job = self._queue.pop(key, None)
        if job is not None:
            job.future.cancel()
            return
        job, child = self._busy, self._child
        if job is None or job.key != key or job.stale or child is None:
            return
        job.stale = True
        job.future.cancel()
        if time.monotonic() - child.started >= RESTART_SPACING:
            self._busy = None
            self._stop(child, f"it was analysing `{job.name}`, replaced by an edit")
            self._pump()

    def warm(self) -> None:
        """Start the child now, if none runs, so that its start-up is over when the first job comes."""
        if self._child is None and self.broken is None and self.unavailable is None:
            self._start()

    def shut_down(self) -> None:
        """The client sent `shutdown`: nothing more will be asked, so end the child now and start none."""
        self.unavailable = "the server is shutting down"
        self._fail_all(Unavailable(self.unavailable))
        self.close()

    def close(self) -> None:
        """Kill the child (the server is going away): no orphan is left behind."""
        child, self._child = self._child, None
        if child is not None:
            child.retired = True
            _kill(child.popen)

    # -- the child ----------------------------------------------------------------------------------
    def _pump(self) -> None:
        """Send the next job to the child, starting one if needed."""
        if self._busy is not None or not self._queue:
            return
        child = self._child or self._start()
        if child is None or not child.ready:
            return  # sent once it is ready
        key, job = self._queue.popitem(last=False)
        try:
            child.write({"id": job.id, "text": job.text, "name": job.name})
        except OSError:  # it is dying: its reader tells, then the job goes to the next child
            self._queue[key] = job
            self._queue.move_to_end(key, last=False)
            return
        self._busy = job
        limit = (self.deadline or 0.0) + GRACE
        job.timer = asyncio.get_running_loop().call_later(limit, self._overdue, child, job, limit)

    def _start(self) -> _Child | None:
        try:
            popen = subprocess.Popen(
                [PYTHON, *isolated.FLAGS, "-c", BOOTSTRAP],  # nothing of the workspace on its sys.path
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                cwd=isolated.folder(),
                creationflags=getattr(subprocess, "CREATE_NO_WINDOW", 0),
            )
        except (OSError, ValueError) as exc:
            self._give_up(f"{PYTHON or 'the interpreter'} cannot be run: {exc}")
            return None
        child = self._child = _Child(popen, time.monotonic())
        if not self._at_exit:
            atexit.register(self._on_exit)
            self._at_exit = True
        loop = asyncio.get_running_loop()
        try:
            child.write({**isolated.hello(), "target": TARGET})
        except OSError:
            log.info("the analysis process %d ended at once", child.pid)  # its reader tells why
        child.timer = loop.call_later(STARTUP_TIMEOUT, self._slow_start, child)
        threading.Thread(target=self._read, args=(loop, child), name=f"dcml-analysis-{child.pid}", daemon=True).start()
        return child

    def _read(self, loop: asyncio.AbstractEventLoop, child: _Child) -> None:
        """On the child's reader thread: each line to the loop, then its end."""
        stdout: IO[bytes] = child.popen.stdout  # type: ignore[assignment]
        for line in stdout:
            try:
                message = json.loads(line)
            except ValueError:
                message = {"garbled": line[:200].decode(errors="replace")}
            if not _call_soon(loop, self._message, child, message):
                return
        _call_soon(loop, self._ended, child, child.popen.wait())

    def _message(self, child: _Child, message: dict[str, Any]) -> None:
        if child is not self._child:
            return
        if "ready" in message:
            self._ready(child, float(message.get("deadline", 0.0)))
        elif "unavailable" in message:
            self.unavailable = str(message["unavailable"])
            self._stop(child, None)
            self._fail_all(Unavailable(self.unavailable))
        elif "id" in message:
            job = self._busy
            if job is None or job.id != message["id"]:
                return
            self._busy = None
            _cancel(job.timer)
            if not job.future.done():
                if "result" in message:
                    job.future.set_result(message["result"])
                else:
                    job.future.set_exception(Failed(str(message.get("error", "no reason given"))))
            self._pump()
        else:
            log.warning("the analysis process %d said something unexpected: %s", child.pid, message)

    def _ready(self, child: _Child, deadline: float) -> None:
        _cancel(child.timer)
        child.ready, self.deadline, self._failed_starts = True, deadline, 0
        seconds = time.monotonic() - child.started
        self.start_seconds.append(seconds)
        self._say(f"dcml-lsp: the control analysis runs in process {child.pid} (started in {seconds:.2f} s)")
        self._pump()

    def _ended(self, child: _Child, code: int) -> None:
        """On the loop: the child's output ended and it exited with `code`."""
        if child is not self._child or child.retired:
            return
        self._child = None
        _cancel(child.timer)
        why = _exit_reason(code)
        if not child.ready:
            self._failed_starts += 1
            log.warning("the analysis process %d stopped while starting (%s)", child.pid, why)
            if self._failed_starts >= MAX_FAILED_STARTS:
                self._give_up(f"it stopped while starting, {self._failed_starts} times ({why})")
                return
        else:
            self._say(
                f"dcml-lsp: the control analysis process {child.pid} stopped ({why}); the next analysis restarts it"
            )
        job, self._busy = self._busy, None
        if job is not None:
            _cancel(job.timer)
            if not job.future.done():
                job.future.set_exception(Lost(f"the analysis process stopped ({why})"))
        self._pump()

    def _overdue(self, child: _Child, job: _Job, limit: float) -> None:
        if job is not self._busy or child is not self._child:
            return
        self._busy = None
        if not job.future.done():
            job.future.set_exception(Failed(f"no answer within {limit:g} s (the analysis process was stopped)"))
        self._stop(child, f"no answer for `{job.name}` within {limit:g} s")
        self._pump()

    def _slow_start(self, child: _Child) -> None:
        if child is not self._child or child.ready:
            return
        used, waited = cpu_seconds(child.pid), time.monotonic() - child.started
        if used is not None and used < STARTUP_CPU and waited + STARTUP_TIMEOUT <= STARTUP_LIMIT:
            log.info(
                "the analysis process %d is still starting after %.0f s (%.1f s of processor: a busy machine)",
                child.pid,
                waited,
                used,
            )
            child.timer = asyncio.get_running_loop().call_later(STARTUP_TIMEOUT, self._slow_start, child)
            return
        self._failed_starts += 1
        self._stop(child, f"not ready within {STARTUP_TIMEOUT:g} s")
        if self._failed_starts >= MAX_FAILED_STARTS:
            self._give_up(f"it was not ready within {STARTUP_TIMEOUT:g} s, {self._failed_starts} times")
        else:
            self._pump()

    def _stop(self, child: _Child, why: str | None) -> None:
        """Kill the child (its reader thread reaps it); the next job starts another."""
        if self._child is child:
            self._child = None
        child.retired = True
        _cancel(child.timer)
        _kill(child.popen)
        if why is not None:
            self._say(f"dcml-lsp: stopped the control analysis process {child.pid}: {why}")

    def _give_up(self, why: str) -> None:
        self.broken = why
        self._say(f"dcml-lsp: the control analysis cannot run in a process of its own ({why})")
        self._fail_all(CannotStart(why))

    def _fail_all(self, error: Exception) -> None:
        jobs = list(self._queue.values())
        self._queue.clear()
        if self._busy is not None:
            jobs.append(self._busy)
            self._busy = None
        for job in jobs:
            _cancel(job.timer)
            if not job.future.done():
                job.future.set_exception(error)

    def _on_exit(self) -> None:
        self.close()


def cpu_seconds(pid: int) -> float | None:
    """The processor time (user and system) process `pid` has used, from /proc; None where the
    system does not say (not Linux)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
        fields = stat[stat.rindex(")") + 2 :].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def _kill(popen: subprocess.Popen) -> None:
    with contextlib.suppress(OSError):  # already gone
        popen.kill()


def _cancel(timer: asyncio.TimerHandle | None) -> None:
    if timer is not None:
        timer.cancel()


def _call_soon(loop: asyncio.AbstractEventLoop, fn: Callable[..., Any], *args: Any) -> bool:
    try:
        loop.call_soon_threadsafe(fn, *args)
    except RuntimeError:  # the loop is closed: the server is going away
        return False
    return True


def _exit_reason(code: int) -> str:
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"
