"""A stand-in for the analysis layer in the language server's analysis process (the target module
of `dcml.lsp.analysis_child`), for test_analysis_process.py.

Each analysis writes `pid first-rate` as a line of `started` in the folder `DCML_FAKE_GATE`, then
waits until the number in its file `released` reaches its line's number (the test releases the
analyses one by one, across every child the server starts), and answers plain data naming the
model and its process. `in_thread` is the same stand-in as a facts stage, for the fallback on the
server's thread (it answers at once)."""

from __future__ import annotations

import os
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

GATE = Path(os.environ.get("DCML_FAKE_GATE", "."))


def prepare() -> float:
    time.sleep(float(os.environ.get("DCML_FAKE_PREPARE", "0")))  # a slow start that uses no processor
    return float(os.environ.get("DCML_FAKE_DEADLINE", "5"))


def rates(text: str) -> list[str]:
    return [line.strip().rstrip(";") for line in text.splitlines() if line.strip().startswith("d(")]


def analyse(text: str, name: str) -> dict[str, Any]:
    found = rates(text)
    with (GATE / "started").open("a", encoding="utf-8") as started:
        started.write(f"{os.getpid()} {found[0]}\n")
    turn = len((GATE / "started").read_text(encoding="utf-8").splitlines())
    while released() < turn:
        time.sleep(0.01)
    return {"summary": f"fake verdict · {name} · in process {os.getpid()}", "constraints": found, "notes": ["fake"]}


def released() -> int:
    try:
        return int((GATE / "released").read_text(encoding="utf-8") or 0)
    except (FileNotFoundError, ValueError):
        return 0


def in_thread(model: Any) -> SimpleNamespace:
    return SimpleNamespace(summary=f"fake verdict · {model.name} · in the server's thread", constraints=(), notes=())
