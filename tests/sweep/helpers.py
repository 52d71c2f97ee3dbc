"""Shared by the sweep tests: a folder with BART's model, a scenario and a sweep file over it; the
table read back; free ports; `dask scheduler` and `dask worker` processes."""

from __future__ import annotations

import contextlib
import csv
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
BIN = Path(sys.executable).parent
#: BART's S-curve in pure Python, fixed steps: about half a second a run, long enough to kill
#: something while the runs are under way.
SLOW = 'engine = "scipy"\nmethod = "RK4"\ndt = 0.004\n'


def folder(tmp: Path, simulation: str = "", sweep: str = "") -> Path:
    """tmp with bart.dcml, s-curve.toml (its [simulation] table given `simulation`) and sweep.toml."""
    shutil.copy(EXAMPLES / "bart.dcml", tmp / "bart.dcml")
    text = (EXAMPLES / "bart-s-curve.toml").read_text(encoding="utf-8")
    head, _, tail = text.partition("[simulation]\n")
    (tmp / "s-curve.toml").write_text(head + "[simulation]\nt_end = 12\n" + simulation + _plot(tail), encoding="utf-8")
    (tmp / "sweep.toml").write_text(sweep or SWEEP, encoding="utf-8")
    return tmp


def _plot(tail: str) -> str:
    return tail[tail.index("[plot]") :]


SWEEP = """\
[sweep]
job = "simulate"
scenario = "s-curve.toml"

[grid]
"params.tt_wheel_radius" = [0.097, 0.1, 0.103]

[sample]
count = 4
seed = 3
"initial.phi_rear" = { normal = [0.0, 0.02] }
"""


def plan_folder(tmp: Path, sweep: str) -> Path:
    """tmp with the differential drive's plan across the room (no optimization: a fraction of a second
    a run) and sweep.toml."""
    shutil.copy(EXAMPLES / "differential-drive.dcml", tmp / "differential-drive.dcml")
    text = (EXAMPLES / "differential-drive-plan.toml").read_text(encoding="utf-8")
    text = text.replace("time_limit = 3 ", "time_limit = 1 ").replace("[plan]\n", "[plan]\noptimize = false\n", 1)
    (tmp / "room.toml").write_text(text, encoding="utf-8")
    (tmp / "sweep.toml").write_text(sweep, encoding="utf-8")
    return tmp


def rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def count_rows(path: Path) -> int:
    try:
        return max(0, path.read_text(encoding="utf-8").count("\n") - 1)
    except OSError:
        return 0


def wait_for(condition, timeout: float = 120.0, what: str = "") -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_dcml(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(BIN / "dcml"), *args], capture_output=True, text=True, cwd=cwd, timeout=600)


def start(command: list[str], log: Path) -> subprocess.Popen[bytes]:
    """A process in a group of its own (so that killing it kills a Nanny and its Worker)."""
    with log.open("ab") as out:
        return subprocess.Popen(command, stdout=out, stderr=out, stdin=subprocess.DEVNULL, start_new_session=True)


def kill(process: subprocess.Popen[bytes]) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=30)


class DaskCluster:
    """`dask scheduler` and `dask worker`s on 127.0.0.1, as separate processes."""

    def __init__(self, tmp: Path, workers: int = 2) -> None:
        self.tmp = tmp
        port = free_port()
        self.address = f"tcp://127.0.0.1:{port}"
        self.scheduler = start(
            [str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            tmp / "scheduler.log",
        )
        self.workers = [self.add_worker(i) for i in range(workers)]
        self.wait(workers)

    def add_worker(self, i: int) -> subprocess.Popen[bytes]:
        command = [str(BIN / "dask"), "worker", self.address, "--nthreads", "1", "--nworkers", "1"]
        command += ["--no-dashboard", "--host", "127.0.0.1", "--local-directory", str(self.tmp / f"w{i}")]
        return start(command, self.tmp / f"worker-{i}.log")

    def wait(self, n: int) -> None:
        from distributed import Client

        with Client(self.address, timeout=60) as client:
            client.wait_for_workers(n, timeout=120)

    def close(self) -> None:
        for process in [*self.workers, self.scheduler]:
            kill(process)
