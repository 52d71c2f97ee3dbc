"""A named pipe given as an output, for every option that writes one (`simulate -o/--plot`, `plan
-o/--plot`, `generate -o DIR` and a pipe among the files it writes, `fmt` on a pipe): never a
hang, never replaced by a regular file, one line naming the file and why (issue 20, item 8).
A pipe someone reads is written into (tests/simulation/test_cli_simulate.py)."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
NOBODY_READS = "No such device or address (a named pipe nobody is reading)"


def dcml(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "dcml.cli.main", *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def _one_line(result: subprocess.CompletedProcess, status: int) -> str:
    assert result.returncode == status, result.stderr
    (line,) = result.stderr.splitlines()
    return line


@pytest.mark.parametrize("option", ["-o", "--plot"])
def test_simulate_onto_a_pipe_nobody_reads(tmp_path, option):
    pipe = tmp_path / ("out.csv" if option == "-o" else "out.png")
    os.mkfifo(pipe)
    result = dcml(
        "simulate", "--scenario", str(EXAMPLES / "differential-drive-circle.toml"), option, pipe.name, cwd=tmp_path
    )
    assert _one_line(result, 2) == f"dcml simulate: error: cannot write {pipe.name}: {NOBODY_READS}"
    assert stat.S_ISFIFO(os.stat(pipe).st_mode) and sorted(os.listdir(tmp_path)) == [pipe.name]


@pytest.mark.parametrize("option", ["-o", "--plot"])
def test_plan_onto_a_pipe_nobody_reads(tmp_path, option):
    pytest.importorskip("ompl")
    pipe = tmp_path / ("path.csv" if option == "-o" else "plan.svg")
    os.mkfifo(pipe)
    scenario = EXAMPLES / "differential-drive-plan.toml"
    result = dcml("plan", "--scenario", str(scenario), "--time", "1", option, pipe.name, cwd=tmp_path)
    assert _one_line(result, 2) == f"dcml plan: error: cannot write {pipe.name}: {NOBODY_READS}"
    assert stat.S_ISFIFO(os.stat(pipe).st_mode) and sorted(os.listdir(tmp_path)) == [pipe.name]


def test_generate_into_a_pipe_given_as_the_folder(tmp_path):
    pytest.importorskip("sympy")
    os.mkfifo(tmp_path / "out")
    result = dcml("generate", str(EXAMPLES / "differential-drive.dcml"), "-t", "python", "-o", "out", cwd=tmp_path)
    assert _one_line(result, 2) == "dcml generate: error: cannot write out: File exists (a named pipe, not a folder)"
    assert stat.S_ISFIFO(os.stat(tmp_path / "out").st_mode)


def test_generate_onto_a_pipe_among_its_files(tmp_path):
    pytest.importorskip("sympy")
    (tmp_path / "out").mkdir()
    pipe = tmp_path / "out" / "differential_drive.py"
    os.mkfifo(pipe)
    result = dcml("generate", str(EXAMPLES / "differential-drive.dcml"), "-t", "python", "-o", "out", cwd=tmp_path)
    assert (
        _one_line(result, 1) == f"dcml generate: error: {Path('out', 'differential_drive.py')} exists and is not a file"
    )
    assert stat.S_ISFIFO(os.stat(pipe).st_mode) and os.listdir(tmp_path / "out") == ["differential_drive.py"]


def test_fmt_of_a_pipe_rewrites_nothing(tmp_path):
    os.mkfifo(tmp_path / "m.dcml")
    result = dcml("fmt", "m.dcml", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.splitlines()[0] == (
        "dcml fmt: error: m.dcml: is a named pipe; only regular files are rewritten"
        " (pipe it through `dcml fmt -` instead)"
    )
    assert stat.S_ISFIFO(os.stat(tmp_path / "m.dcml").st_mode)
