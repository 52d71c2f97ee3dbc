"""The motion commands' child process (`dcml.jobs.motion_child`): its JSON-lines messages stay apart
from what libraries print, it does not outlive the server, and it writes no output through a link."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest
from dcml import motion_contract as contract

from .test_motion_commands import DIFF, TIMEOUT, needs_sympy

NOISY = """
import os, sys
from dcml.jobs import motion_child as motion_job
real = motion_job.JOBS["analyze"]
def noisy(job, stop):
    os.write(1, b"a C++ library's log line\\n")  # as OMPL's would be
    print("a Python library's print")
    return real(job, stop)
motion_job.JOBS["analyze"] = noisy
sys.exit(motion_job.main())
"""


def _job(tmp_path: Path, kind: str) -> bytes:
    path = tmp_path / "diff.dcml"
    path.write_text(DIFF, encoding="utf-8")
    job = {"kind": kind, "uri": path.as_uri(), "path": str(path), "text": DIFF, "model": "DifferentialDrive"}
    return (json.dumps({**job, "scenario": None, "at": None, "outDir": str(tmp_path / "out")}) + "\n").encode()


@needs_sympy
def test_the_child_keeps_its_messages_apart_from_what_libraries_print(tmp_path):
    child = subprocess.Popen(
        [sys.executable, "-c", NOISY], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    child.stdin.write(_job(tmp_path, "analyze"))
    child.stdin.flush()
    out = child.stdout.readline()
    lines = [out]
    while out and b'"result"' not in out and b'"error"' not in out:
        out = child.stdout.readline()
        lines.append(out)
    child.stdin.close()
    child.wait(TIMEOUT)
    err = child.stderr.read()
    messages = [json.loads(line) for line in lines if line]
    assert "result" in messages[-1] and messages[-1]["result"]["model"] == "DifferentialDrive"
    assert b"a C++ library's log line" in err and b"a Python library's print" in err


def test_the_child_ends_when_the_server_goes_away(tmp_path):
    """A simulation nobody waits for any more is not run to its end (stdin closed: the server is gone)."""
    child = subprocess.run(
        [sys.executable, "-m", "dcml.jobs.motion_child"],
        input=_job(tmp_path, "analyze"),
        capture_output=True,
        timeout=60,
    )
    assert child.returncode == 0 and b'"result"' not in child.stdout


# -- outputs: checked again just before writing (issue 20, A2) -------------------------------------
def motion_job(tmp_path: Path, kind: str) -> dict:
    """The answer of one motion job run alone (its input kept open until it answers)."""
    child = subprocess.Popen(
        [sys.executable, "-m", "dcml.jobs.motion_child"], stdin=subprocess.PIPE, stdout=subprocess.PIPE
    )
    try:
        child.stdin.write(_job(tmp_path, kind))
        child.stdin.flush()
        while True:
            message = json.loads(child.stdout.readline())
            if "progress" not in message:
                return message
    finally:
        child.stdin.close()
        child.wait(120)


@needs_sympy
def test_the_motion_job_refuses_a_link_put_there_after_the_server_checked(tmp_path):
    victim = tmp_path / "late.txt"
    victim.write_text("the user's own file\n", encoding="utf-8")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / contract.outputs("analyze", "DifferentialDrive")["report"]).symlink_to(victim)
    answer = motion_job(tmp_path, "analyze")
    assert answer["error"]["kind"] == "output" and "symbolic link" in answer["error"]["message"], answer
    assert victim.read_text("utf-8") == "the user's own file\n"


@needs_sympy
def test_the_motion_job_refuses_an_output_folder_that_became_a_link(tmp_path):
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    (tmp_path / "out").symlink_to(outside, target_is_directory=True)
    answer = motion_job(tmp_path, "analyze")
    assert answer["error"]["kind"] == "output" and "leads to" in answer["error"]["message"], answer
    assert not (outside / contract.outputs("analyze", "DifferentialDrive")["report"]).exists()


# -- the document as the editor has it (issue 21) ---------------------------------------------------
needs_ompl = pytest.mark.skipif(importlib.util.find_spec("ompl") is None, reason="the plan extra (OMPL)")
PLAN = (Path(__file__).resolve().parents[2] / "examples" / "differential-drive-plan.toml").read_text("utf-8")


def _plan_job(tmp_path: Path, wait: bool) -> dict:
    """The answer of the plan job on the document's text (`DIFF`) while the file on disk is an older,
    broken version; `wait`: its input kept open until it answers (else closed at once: the server
    went away, so the plan stops before its first control)."""
    path = tmp_path / "differential-drive.dcml"
    path.write_text(DIFF.replace("END;", "d(x) = ;\nEND;", 1), encoding="utf-8")  # unsaved: the fix
    scenario = tmp_path / "plan.toml"
    scenario.write_text(PLAN.replace("time_limit = 3", "time_limit = 0.5"), encoding="utf-8")
    job = {"kind": "plan", "uri": path.as_uri(), "path": str(path), "text": DIFF, "model": "DifferentialDrive"}
    job = {**job, "scenario": str(scenario), "at": None, "outDir": str(tmp_path / "out")}
    child = subprocess.Popen(
        [sys.executable, "-m", "dcml.jobs.motion_child"], stdin=subprocess.PIPE, stdout=subprocess.PIPE
    )
    try:
        child.stdin.write((json.dumps(job) + "\n").encode())
        child.stdin.flush()
        if not wait:
            child.stdin.close()
        while True:
            message = json.loads(child.stdout.readline())
            if "progress" not in message:
                return message
    finally:
        if not child.stdin.closed:
            child.stdin.close()
        child.wait(TIMEOUT)


@needs_ompl
def test_the_plan_job_plans_the_documents_text_not_the_file_on_disk(tmp_path):
    """The buffer's text is the model planned, as for simulate: the file on disk is not read; the
    scenario's other paths are its own."""
    answer = _plan_job(tmp_path, wait=True)
    assert "result" in answer, answer
    result = answer["result"]
    assert result["model"] == "DifferentialDrive" and result["details"]["planner"] == "rrt"
    assert result["details"]["steps"] > 0 and not result["cancelled"]
    assert (tmp_path / "out" / contract.outputs("plan", "DifferentialDrive")["csv"]).is_file()


@needs_ompl
def test_a_plan_stopped_before_its_first_control_is_drawn(tmp_path):
    """Stopped at once, the plan is the start alone: drawn and written, not an internal error."""
    answer = _plan_job(tmp_path, wait=False)
    assert "result" in answer, answer
    assert answer["result"]["cancelled"] and answer["result"]["details"]["controls"] == []
    assert answer["result"]["svg"].lstrip().startswith("<?xml")
