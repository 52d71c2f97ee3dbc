"""`bench/bench_lsp.py --hog N`: the busy loops it starts beside the bench stop when it ends, however
it ends (an exception, Ctrl-C, SIGTERM), and each loop ends by itself when the bench is killed."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "bench"

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")


def alive(pid: int) -> bool:
    """Whether the process runs (a zombie left for a reaper that never comes does not)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] not in "ZX"


def gone(pids: list[int], within: float = 60.0) -> bool:
    deadline = time.monotonic() + within
    while any(alive(p) for p in pids):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.1)
    return True


def test_the_busy_loops_stop_when_the_bench_raises(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.syspath_prepend(str(BENCH))
    import bench_lsp

    with pytest.raises(RuntimeError), bench_lsp.Hogs(2, every=0.05) as hogs:
        pids = [p.pid for p in hogs.processes]
        assert len(pids) == 2 and all(alive(p) for p in pids)
        time.sleep(0.2)
        raise RuntimeError("the bench failed")
    assert gone(pids, within=10)
    assert hogs.loads, "no load average was sampled"


#: The bench's own `main`, with its wait for the load average replaced by printing the loops' ids
#: and sleeping (a signal then ends it).
DRIVER = """
import sys, time
sys.path.insert(0, sys.argv[1])
import bench_lsp
def settle(self, level):
    print(*[p.pid for p in self.processes], flush=True)
    time.sleep(120)
bench_lsp.Hogs.settle = settle
sys.argv = ["bench_lsp.py", "--hog", "2", "--baseline-only"]
bench_lsp.main()
"""


def start_driver() -> tuple[subprocess.Popen, list[int]]:
    driver = subprocess.Popen(
        [sys.executable, "-c", DRIVER, str(BENCH)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True
    )
    line = driver.stdout.readline()
    while line.startswith("at the start"):
        line = driver.stdout.readline()
    pids = [int(p) for p in line.split()]
    assert len(pids) == 2 and all(alive(p) for p in pids), line
    return driver, pids


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_the_busy_loops_stop_when_the_bench_is_interrupted(sig: signal.Signals):
    driver, pids = start_driver()
    try:
        driver.send_signal(sig)
        assert driver.wait(30) != 0
    finally:
        driver.kill()
    assert gone(pids, within=10)


def test_a_busy_loop_ends_by_itself_when_the_bench_is_killed():
    driver, pids = start_driver()
    driver.kill()  # SIGKILL: no cleanup runs in the bench
    driver.wait(30)
    assert gone(pids), "a busy loop outlived the bench"
