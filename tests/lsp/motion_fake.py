"""A stand-in for `dcml.jobs.motion_child` (the motion commands' child process), for
test_motion_queue.py: the server under test runs this file instead (see `BOOT` there).

It reads its job (one JSON line), counts the server's children that run this file at that moment
(itself included: from /proc, the parent's children whose command line names this file) and writes
`{"pid", "running", "model", "scenario", "outDir"}` as a line of `started` in the folder
`DCML_MOTION_FAKE_GATE`. It then reports progress, waits while the file `hold` exists in that folder
(the test holds the runs it started, and releases them), writes the plot into the output folder and
answers with a result of the contract's shape."""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

GATE = Path(os.environ.get("DCML_MOTION_FAKE_GATE", "."))
NAME = Path(__file__).name.encode()


def siblings() -> int:
    """The processes with this one's parent that run this file (a zombie has no command line)."""
    count = 0
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:  # gone meanwhile
            continue
        ppid = int(stat[stat.rindex(")") + 2 :].split()[1])
        if ppid == os.getppid() and NAME in cmdline:
            count += 1
    return count


def say(message: dict) -> None:
    sys.stdout.write(json.dumps(message) + "\n")
    sys.stdout.flush()


def main() -> None:
    job = json.loads(sys.stdin.readline())
    record = {"pid": os.getpid(), "running": siblings()} | {k: job[k] for k in ("model", "scenario", "outDir")}
    with open(GATE / "started", "a", encoding="utf-8") as started:
        started.write(json.dumps(record) + "\n")
    say({"progress": "fake run", "percentage": 50})
    while (GATE / "hold").exists():
        time.sleep(0.02)
    out = Path(job["outDir"])
    out.mkdir(parents=True, exist_ok=True)
    plot = out / f"{job['model']}.simulation.svg"
    plot.write_text("<svg xmlns='http://www.w3.org/2000/svg'/>", encoding="utf-8")
    kind = job["kind"]
    say(
        {
            "result": {
                "command": f"dcml.{kind}",
                "model": job["model"],
                "uri": job["uri"],
                "scenario": job["scenario"],
                "summary": f"fake {kind} in process {os.getpid()}",
                "details": {"pid": os.getpid()},
                "files": {"plot": str(plot)},
                "outputDir": str(out),
                "svg": plot.read_text("utf-8"),
                "cancelled": False,
            }
        }
    )


if __name__ == "__main__":
    main()
