"""Shared by the planning tests: OMPL present (or the test skipped, or failed in CI), scenarios
written next to the example models, `dcml plan` as a child process."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
BART = EXAMPLES / "bart-plan.toml"
DRIVE = EXAMPLES / "differential-drive-plan.toml"


def require_ompl() -> None:
    """Skip when OMPL (the `plan` extra) is missing, or fail when DCML_REQUIRE_TOOLCHAINS=1 (CI)."""
    if importlib.util.find_spec("ompl") is not None:
        return
    message = "OMPL (the plan extra) is not installed"
    if os.environ.get("DCML_REQUIRE_TOOLCHAINS") == "1":
        pytest.fail(f"{message} (DCML_REQUIRE_TOOLCHAINS=1)")
    pytest.skip(message)


def scenario(folder: Path, text: str, name: str = "s.toml") -> Path:
    """A scenario file in `folder` whose model file is found among the examples."""
    path = folder / name
    path.write_text(text.replace('file = "', f'file = "{EXAMPLES.as_posix()}/'), encoding="utf-8")
    return path


def plan_command(*args: str, env: dict | None = None, **options) -> subprocess.Popen:
    """`dcml plan ARGS…` started as a child process (stdout, stderr piped)."""
    return subprocess.Popen(
        [sys.executable, "-m", "dcml.cli.main", "plan", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        **options,
    )


def dcml_plan(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    child = plan_command(*args, env=env)
    out, err = child.communicate(timeout=300)
    return subprocess.CompletedProcess(child.args, child.returncode, out, err)


DRIVE_TEXT = """
[model]
file = "differential-drive.dcml"

[initial]
x = 0.2
y = 0.2
theta = 0

[plan]
planner = "rrt"
time_limit = 2
robot_radius = 0.1

[plan.goal]
x = 1.5
y = 0.2
tolerance = 0.2

[plan.bounds]
x = [0, 2]
y = [0, 1]

[[plan.obstacles]]
circle = [0.9, 0.8, 0.2]
"""
