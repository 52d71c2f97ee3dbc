"""The language server's analysis process (started by `analysis_process`): the control analyses run
here, so SymPy (pure Python) never holds the server's interpreter lock.

One JSON object per line each way; plain data only:

    server → child, first:  {"path": the server's trusted sys.path, "sites": site folders, "target": module name}
    child → server:         {"ready": pid, "deadline": seconds}  once the target is imported
                            {"unavailable": why}                  (no analysis layer) and it ends
    server → child:         {"id": n, "text": model text, "name": model name}
    child → server:         {"id": n, "result": the analysis's JSON} or {"id": n, "error": why}

The target module has `prepare()` (its heavy imports; returns the deadline that bounds one
analysis) and `analyse(text, name)` (a plain dict); this module is the default target. The child
ends as soon as its standard input does (the server went away, however it ended), even in the
middle of an analysis, so it never outlives the server."""

from __future__ import annotations

import importlib
import json
import os
import queue
import sys
import threading
from typing import IO, Any

from .isolated import SETUP

#: What the interpreter runs (`python -I -c`, see `isolated`): it takes the server's trusted sys.path
#: before importing this module.
READ_HELLO = "import json, sys\nhello = json.loads(sys.stdin.buffer.readline())\n"
BOOTSTRAP = READ_HELLO + SETUP + "from dcml.lsp.analysis_child import serve\nserve(hello)\n"


def prepare() -> float:
    from .. import analysis  # SymPy: the second or so a (re)start costs

    return analysis.DEFAULT_DEADLINE


def analyse(text: str, name: str) -> dict[str, Any]:
    """The control analysis of the model `name` in `text` (a model's text: see `Model.text`)."""
    from ..analysis import analyze_control
    from ..language import analyze

    model = next((m for m in analyze(text).models if m.name == name), None)
    if model is None:
        raise ValueError(f"no model `{name}` in the text sent to the analysis process")
    return analyze_control(model).to_json()


def one_line(error: BaseException) -> str:
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


#: The child's niceness: background work, so the server and the editor get a shared core first.
NICENESS = 10


def serve(hello: dict[str, Any]) -> None:
    if hasattr(os, "nice"):  # (not on Windows)
        os.nice(NICENESS)
    replies = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # a stray print goes to stderr, not into the replies
    jobs: queue.SimpleQueue[dict[str, Any]] = queue.SimpleQueue()
    threading.Thread(target=_read, args=(sys.stdin.buffer, jobs), name="dcml-analysis-input", daemon=True).start()
    try:
        target = importlib.import_module(hello["target"])
        deadline = float(target.prepare())
    except Exception as exc:  # ImportError mostly: said once, and the server stops asking
        _send(replies, {"unavailable": one_line(exc)})
        return
    _send(replies, {"ready": os.getpid(), "deadline": deadline})
    while True:
        job = jobs.get()
        try:
            reply = {"id": job["id"], "result": target.analyse(job["text"], job["name"])}
        except Exception as exc:  # the model's failure, for its hover
            reply = {"id": job["id"], "error": one_line(exc)}
        _send(replies, reply)


def _send(stream: IO[bytes], message: dict[str, Any]) -> None:
    stream.write(json.dumps(message).encode() + b"\n")
    stream.flush()


def _read(stream: IO[bytes], jobs: queue.SimpleQueue[dict[str, Any]]) -> None:
    for line in stream:
        jobs.put(json.loads(line))
    os._exit(0)  # the server closed its end (or died): nobody wants an answer
