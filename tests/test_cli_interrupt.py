"""Ctrl-C in any command: SIGINT sent to a real `dcml` child mid-run gives one line on standard
error (`dcml CMD: interrupted`), exit status 130, no traceback and no partial file (issue 20, item 7).

The child is caught mid-run where it waits for its input (standard input, or a scenario that is a
named pipe nobody writes), so the signal comes after its imports and inside the command; and in a
native simulation, in the middle of one C call of seconds."""

from __future__ import annotations

import os
import platform
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from dcml.simulation import native

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
#: Long enough to be imported and working on a loaded machine (a native run, which waits on nothing).
SETTLE = 6.0
#: How long a child may take to reach its wait (its imports, at load 15 and niceness 15: over 6 s).
READY_WITHIN = 120.0
#: Linux's numbers of the calls a waiting child is blocked in, read and openat, by machine (elsewhere: the settle).
READ, OPENAT = {"x86_64": (0, 257), "aarch64": (63, 56)}.get(platform.machine(), (None, None))


def _blocked_in(call: int | None, first_argument: int | None = None) -> Callable[[int], bool | None]:
    """Whether the child's main thread is blocked in the system call `call` (on the file descriptor
    `first_argument`), read from /proc/PID/syscall; None where that cannot be read (then the settle)."""

    def blocked(pid: int) -> bool | None:
        if call is None:
            return None
        try:
            fields = Path(f"/proc/{pid}/syscall").read_text().split()
        except OSError:
            return None
        if not fields or not fields[0].isdigit() or int(fields[0]) != call:
            return False
        return first_argument is None or int(fields[1], 16) == first_argument

    return blocked


READING_STDIN = _blocked_in(READ, 0)
OPENING = _blocked_in(OPENAT)


def _interrupt(
    args: list[str], cwd: Path, settle: float = SETTLE, ready: Callable[[int], bool | None] | None = None
) -> subprocess.CompletedProcess:
    """Run `dcml ARGS`, send SIGINT once it waits where `ready` says (a fixed settle without one, or
    where /proc cannot tell), and give its result."""
    child = subprocess.Popen(
        [sys.executable, "-m", "dcml.cli.main", *args],
        stdin=subprocess.PIPE,  # kept open, never written: a command reading it waits there
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd,
    )
    try:
        _wait_until_ready(child, settle, ready)
        assert child.poll() is None, child.communicate()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=60)
    finally:
        child.kill()
    return subprocess.CompletedProcess(child.args, child.returncode, out, err)


def _wait_until_ready(child: subprocess.Popen, settle: float, ready: Callable[[int], bool | None] | None) -> None:
    answer = None if ready is None else ready(child.pid)
    if answer is None:
        time.sleep(settle)
        return
    began = time.monotonic()
    while not answer and child.poll() is None and time.monotonic() - began < READY_WITHIN:
        time.sleep(0.05)
        answer = ready(child.pid)
    time.sleep(0.2)  # inside the wait for sure, not on its way into it


def _assert_interrupted(result: subprocess.CompletedProcess, command: str) -> None:
    assert result.returncode == 130, result.stderr
    assert result.stderr == f"dcml {command}: interrupted\n"
    assert result.stdout == ""


@pytest.mark.parametrize(
    ("command", "args"),
    [
        ("check", ["-"]),
        ("fmt", ["-"]),
        ("info", ["-"]),
        ("analyze", ["-"]),
        ("generate", ["-", "--target", "python", "-o", "out"]),
    ],
)
def test_ctrl_c_while_a_command_reads_its_input(tmp_path, command, args):
    result = _interrupt([command, *args], tmp_path, ready=READING_STDIN)
    _assert_interrupted(result, command)
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no output folder, no file


@pytest.mark.parametrize("command", ["simulate", "plan"])
def test_ctrl_c_while_a_scenario_is_opened(tmp_path, command):
    fifo = tmp_path / "scenario.toml"
    os.mkfifo(fifo)  # opening it waits for a writer that never comes
    result = _interrupt([command, "--scenario", str(fifo), "-o", str(tmp_path / "out.csv")], tmp_path, ready=OPENING)
    _assert_interrupted(result, command)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scenario.toml"]


@pytest.mark.skipif(native.unavailable() is not None, reason="no C compiler: no native engine")
@pytest.mark.parametrize("method", ["RK45", "DOP853"])
def test_ctrl_c_in_the_middle_of_a_native_simulation(tmp_path, method):
    """Before: one C call ran to its end (minutes for this run), Ctrl-C waiting for it."""
    model = EXAMPLES / "differential-drive.dcml"
    args = ["simulate", str(model), "--x0", "x=0", "y=0", "theta=0", "-u", "u_l=4", "u_r=6", "--method", method]
    args += ["--t", "1e8", "--dt", "100", "--engine", "native", "-o", str(tmp_path / "run.csv")]
    result = _interrupt(args, tmp_path, settle=SETTLE + 2)
    _assert_interrupted(result, "simulate")
    assert not (tmp_path / "run.csv").exists() and not list(tmp_path.glob(".run.csv.*"))
